# The reference ResNet-18 FCN (no BatchNorm, stride-1 stages at 24x24): for GPUs.
name: paper

# The reference ResNet-18 FCN (no BatchNorm, stride-1 stages at 24x24, about 13 GFLOP per map): for GPUs.
name: paper
kwargs: {}

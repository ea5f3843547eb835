"""herd: HeRD (hierarchical RL + diffusion) for box delivery, built on TorchRL."""

__version__ = "0.1.0"

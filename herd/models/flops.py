"""Parameter and FLOP counts of a Q-network at batch 1 (FLOPs = 2 x multiply-adds, torch's flop counter)."""

from __future__ import annotations

import torch
from torch import nn
from torch.utils.flop_counter import FlopCounterMode

from herd.models.spatial_qnet import OBS_SHAPE


def count_params(net: nn.Module) -> int:
    """Trainable parameters."""
    return sum(p.numel() for p in net.parameters() if p.requires_grad)


def count_flops(net: nn.Module, batch_size: int = 1) -> int:
    """Forward FLOPs on a uint8 batch (convolutions and matmuls; elementwise ops are not counted)."""
    obs = torch.zeros(batch_size, *OBS_SHAPE, dtype=torch.uint8)
    counter = FlopCounterMode(display=False)
    with torch.no_grad(), counter:
        net(obs)
    return int(counter.get_total_flops())


def receptive_field(net: nn.Module, row: int = 48, col: int = 48, seed: int = 0) -> float:
    """Fraction of input pixels that reach the Q-value at (row, col): nonzero input gradient, any channel."""
    g = torch.Generator().manual_seed(seed)
    x = torch.rand(1, *OBS_SHAPE, generator=g).requires_grad_(True)
    net(x)[0, row * OBS_SHAPE[2] + col].backward()
    return float((x.grad.abs().sum(1) > 0).float().mean())

"""Q-networks over the 96x96 spatial action map (torch lives here, never in herd.world)."""

from __future__ import annotations

from torch import nn

from herd.models.lite_qnet import LiteQNet
from herd.models.resnet_fcn import ResNetFCN
from herd.models.spatial_qnet import OBS_SHAPE, SpatialQNet

QNETS: dict[str, type[SpatialQNet]] = {"paper": ResNetFCN, "lite": LiteQNet}


def make_qnet(name: str, **kw) -> nn.Module:
    """Build the Q-network named by the `qnet` config group (`paper` or `lite`)."""
    if name not in QNETS:
        raise ValueError(f"unknown qnet {name!r}; valid: {sorted(QNETS)}")
    return QNETS[name](**kw)


__all__ = ["OBS_SHAPE", "QNETS", "LiteQNet", "ResNetFCN", "SpatialQNet", "make_qnet"]

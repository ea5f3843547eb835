"""Networks (torch lives here, never in herd.world): Q-networks over the 96x96 spatial action map and the
diffusion policy's ConditionalUnet1D."""

from __future__ import annotations

from torch import nn

from herd.models.lite_qnet import LiteQNet
from herd.models.resnet_fcn import ResNetFCN
from herd.models.spatial_qnet import OBS_SHAPE, SpatialQNet
from herd.models.unet1d import ConditionalUnet1D

QNETS: dict[str, type[SpatialQNet]] = {"paper": ResNetFCN, "lite": LiteQNet}


def make_qnet(name: str, **kw) -> nn.Module:
    """Build the Q-network named by the `qnet` config group (`paper` or `lite`)."""
    if name not in QNETS:
        raise ValueError(f"unknown qnet {name!r}; valid: {sorted(QNETS)}")
    return QNETS[name](**kw)


# ConditionalUnet1D keyword sets of the `diffusion` config group (conf/diffusion/*.yaml `kwargs`; the lite
# choice is measured in experiments/diffusion_lite_design.md). Keep the two in step.
UNET_PRESETS: dict[str, dict] = {
    "paper": {"down_dims": (256, 512, 1024), "kernel_size": 5, "n_groups": 8, "step_embed_dim": 256},
    "lite": {"down_dims": (32, 64), "kernel_size": 5, "n_groups": 8, "step_embed_dim": 32},
}


def make_unet(preset: str | None = "lite", **kw) -> ConditionalUnet1D:
    """Build the diffusion U-Net from a preset (`paper`, `lite`) with `kw` overriding its keywords.

    `make_unet(None, **cfg.diffusion.kwargs)` builds from the config's kwargs alone (the config is the
    record a checkpoint keeps; the presets here are its defaults).
    """
    if preset is not None and preset not in UNET_PRESETS:
        raise ValueError(f"unknown diffusion preset {preset!r}; valid: {sorted(UNET_PRESETS)}")
    base = dict(UNET_PRESETS[preset]) if preset is not None else {}
    return ConditionalUnet1D(**{**base, **kw})


__all__ = [
    "OBS_SHAPE",
    "QNETS",
    "UNET_PRESETS",
    "ConditionalUnet1D",
    "LiteQNet",
    "ResNetFCN",
    "SpatialQNet",
    "make_qnet",
    "make_unet",
]

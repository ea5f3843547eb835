"""Shared input/output handling of the spatial-action-map Q-networks (uint8 maps in, flat Q-values out)."""

from __future__ import annotations

import torch
from torch import nn

from herd.world.config import LOCAL_MAP_PIXELS, NUM_ACTIONS

OBS_CHANNELS = 4
OBS_SHAPE = (OBS_CHANNELS, LOCAL_MAP_PIXELS, LOCAL_MAP_PIXELS)


def obs_scale(obs: torch.Tensor) -> float:
    """The factor that maps an observation to [0,1]: 1/255 for uint8 (torchvision ToTensor), 1 for floats."""
    if obs.dtype == torch.uint8:
        return 1.0 / 255
    if obs.is_floating_point():
        return 1.0
    raise ValueError(f"observation dtype must be uint8 (or float already in [0,1]), got {obs.dtype}")


class SpatialQNet(nn.Module):
    """Base class: subclasses map a raw [B,4,96,96] observation (uint8, or float in [0,1]) to [B,1,96,96]."""

    channels_last: bool = False  # set by use_channels_last(): the input is converted to match the weights

    def use_channels_last(self, enabled: bool = True) -> SpatialQNet:
        """Store the conv weights channels-last (NHWC) and feed the input so, or back to NCHW; in place.

        Why: oneDNN's NCHW path reorders every small-channel activation to its blocked layout and back.
        On the AVX-512 CPU of experiments/speed it pays with bf16 only (whose NHWC kernels are the fast
        ones); alone, the lite update at batch 32 took about as long as NCHW.
        The arithmetic is the same, the summation order not: float-tolerance equal, not bit-identical.
        """
        self.to(memory_format=torch.channels_last if enabled else torch.contiguous_format)
        self.channels_last = bool(enabled)
        return self

    def q_map(self, obs: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def as_float(self, obs: torch.Tensor) -> torch.Tensor:
        """The observation as float32 (unscaled) in the weights' layout. Converted after the cast: a uint8
        NHWC copy took 2.2 ms at batch 32 here, the float one 1.3 ms (PyTorch's byte permute is scalar)."""
        x = obs.float()
        return x.contiguous(memory_format=torch.channels_last) if self.channels_last else x

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """[*B,4,96,96] -> [*B,9216]; any leading batch dims, none included (QValueActor may call it
        unbatched). Flat index = row * 96 + col."""
        if obs.dim() < 3 or tuple(obs.shape[-3:]) != OBS_SHAPE:
            raise ValueError(
                f"observation must be [*B,4,96,96] (e.g. [B,4,96,96] or [4,96,96]), got {tuple(obs.shape)}"
            )
        obs_scale(obs)  # dtype check before any work
        lead = obs.shape[:-3]
        q = self.q_map(obs.reshape(-1, *OBS_SHAPE))
        return q.reshape(*lead, NUM_ACTIONS)

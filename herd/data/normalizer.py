"""Per-dimension min/max ("limits") normalisation to [-1, 1], fitted on the training demonstrations.

The diffusion model clips its predicted x0 to [-1, 1] (reference §10), so waypoints and conditions are
mapped linearly from their training range onto it. The normaliser is an nn.Module of buffers: it is
saved with the model's state_dict (a checkpoint describes itself) or on its own with save/load.
"""

from __future__ import annotations

import os
from collections.abc import Mapping

import torch
from torch import nn

RANGE_EPS = 1e-4  # a dimension whose training range is smaller than this is only shifted (scale 1)


class LimitsNormalizer(nn.Module):
    """y = scale * x + offset per last-axis dimension, [min, max] -> [-1, 1].

    A (nearly) constant dimension, such as the receptacle corners in a one-room dataset, keeps scale 1
    and is shifted so that its training value maps to 0, instead of dividing by a zero range.
    """

    def __init__(self, dim: int) -> None:
        super().__init__()
        self.dim = int(dim)
        self.register_buffer("scale", torch.ones(dim))
        self.register_buffer("offset", torch.zeros(dim))
        self.register_buffer("input_min", torch.full((dim,), -1.0))
        self.register_buffer("input_max", torch.ones(dim))

    @classmethod
    def fit(cls, x: torch.Tensor, range_eps: float = RANGE_EPS) -> LimitsNormalizer:
        """Fit on samples x [..., D] (every leading index is one sample of the D dimensions)."""
        x = torch.as_tensor(x).detach().to(torch.float64)
        if x.ndim < 1 or x.numel() == 0:
            raise ValueError(f"cannot fit a normaliser on an empty tensor of shape {tuple(x.shape)}")
        if not torch.isfinite(x).all():
            raise ValueError("cannot fit a normaliser on data with NaN or infinity")
        flat = x.reshape(-1, x.shape[-1])
        lo, hi = flat.min(dim=0).values, flat.max(dim=0).values
        span = hi - lo
        flat_dims = span < range_eps
        scale = 2.0 / torch.where(flat_dims, torch.full_like(span, 2.0), span)  # 1 on flat dimensions
        offset = torch.where(flat_dims, -(lo + hi) / 2, -1.0 - scale * lo)
        norm = cls(flat.shape[1])
        norm.scale.copy_(scale)
        norm.offset.copy_(offset)
        norm.input_min.copy_(lo)
        norm.input_max.copy_(hi)
        return norm

    def normalize(self, x: torch.Tensor) -> torch.Tensor:
        """Map x [..., D] to the normalised space (training data lands in [-1, 1])."""
        self._check(x)
        return x * self.scale.to(x.dtype) + self.offset.to(x.dtype)

    def unnormalize(self, y: torch.Tensor) -> torch.Tensor:
        """Inverse of normalize."""
        self._check(y)
        return (y - self.offset.to(y.dtype)) / self.scale.to(y.dtype)

    forward = normalize

    def _check(self, x: torch.Tensor) -> None:
        if x.shape[-1] != self.dim:
            raise ValueError(f"normaliser of {self.dim} dimensions got a tensor of shape {tuple(x.shape)}")

    def extra_repr(self) -> str:
        return f"dim={self.dim}"


class DemoNormalizer(nn.Module):
    """One LimitsNormalizer per dataset key (`state` [24], `goal` [2], `waypoints` [2] per point)."""

    def __init__(self, dims: Mapping[str, int]) -> None:
        super().__init__()
        self.fields = nn.ModuleDict({k: LimitsNormalizer(d) for k, d in dims.items()})

    @classmethod
    def fit(cls, data: Mapping[str, torch.Tensor], range_eps: float = RANGE_EPS) -> DemoNormalizer:
        """Fit each key on its tensor [..., D]."""
        norm = cls({k: int(v.shape[-1]) for k, v in data.items()})
        for k, v in data.items():
            norm.fields[k] = LimitsNormalizer.fit(v, range_eps)
        return norm

    def __getitem__(self, key: str) -> LimitsNormalizer:
        return self.fields[key]

    def keys(self) -> list[str]:
        return list(self.fields.keys())

    def normalize(self, batch: Mapping[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """The batch with every key this normaliser knows normalised (others passed through)."""
        return {k: self.fields[k].normalize(v) if k in self.fields else v for k, v in batch.items()}

    def unnormalize(self, batch: Mapping[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        return {k: self.fields[k].unnormalize(v) if k in self.fields else v for k, v in batch.items()}

    def save(self, path: str | os.PathLike) -> None:
        """Write dims and buffers (tensors and ints only: loadable with weights_only=True)."""
        torch.save({"dims": {k: m.dim for k, m in self.fields.items()}, "state_dict": self.state_dict()}, path)

    @classmethod
    def load(cls, path: str | os.PathLike) -> DemoNormalizer:
        blob = torch.load(path, map_location="cpu", weights_only=True)
        return cls.from_state_dict(blob["state_dict"], blob["dims"])

    @classmethod
    def from_state_dict(
        cls, state_dict: Mapping[str, torch.Tensor], dims: Mapping[str, int] | None = None
    ) -> DemoNormalizer:
        """Rebuild from a state_dict alone (e.g. the `normalizer.` part of a model checkpoint)."""
        if dims is None:
            dims = {k.split(".")[1]: int(v.shape[0]) for k, v in state_dict.items() if k.endswith(".scale")}
        norm = cls(dims)
        norm.load_state_dict(state_dict)
        return norm

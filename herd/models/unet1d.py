"""ConditionalUnet1D: the noise-prediction network of the diffusion path policy (reference §10).

A 1-D U-Net over the waypoint axis of a path [B, T, 2]. Every residual block is FiLM-conditioned on one
global vector, the sinusoidal diffusion-timestep embedding (through an MLP) concatenated with the
observation (24 state numbers + the 2-number goal). diffusers has no 1-D U-Net with global FiLM
conditioning (shared/reference/ECOSYSTEM.md (e)), so this one is written here; the noise schedules
come from diffusers (herd.policies.diffusion_sampler).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
import torch.nn.functional as F
from torch import nn


class SinusoidalEmbedding(nn.Module):
    """Transformer-style sin/cos embedding of a (float) diffusion timestep: [B] -> [B, dim]."""

    def __init__(self, dim: int) -> None:
        super().__init__()
        if dim < 2 or dim % 2:
            raise ValueError(f"the timestep embedding needs an even size >= 2, got {dim}")
        half = dim // 2
        # frequencies 1 .. 1/10000 on a log scale; not a parameter, not saved (rebuilt from dim)
        freqs = torch.exp(-math.log(10000.0) * torch.arange(half, dtype=torch.float32) / max(half - 1, 1))
        self.register_buffer("freqs", freqs, persistent=False)

    def forward(self, t: torch.Tensor) -> torch.Tensor:
        arg = t.to(self.freqs.dtype)[:, None] * self.freqs[None, :]  # [B, dim/2]
        return torch.cat((arg.sin(), arg.cos()), dim=-1)  # [B, dim]


def mish(x: torch.Tensor) -> torch.Tensor:
    """Mish, x * tanh(softplus(x)), as three vectorised ops.

    Same function as F.mish (to float32 rounding), but on this CPU torch's fused mish kernel is 2x slower
    at training batch sizes than tanh and softplus apart (experiments/diffusion_lite_design.md).
    """
    return x * torch.tanh(F.softplus(x))


class ConvBlock1D(nn.Module):
    """Conv1d (same length) -> GroupNorm -> Mish: the unit every residual block is made of."""

    def __init__(self, c_in: int, c_out: int, kernel_size: int, n_groups: int) -> None:
        super().__init__()
        self.conv = nn.Conv1d(c_in, c_out, kernel_size, padding=kernel_size // 2)
        self.norm = nn.GroupNorm(n_groups, c_out)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        # x [B, C_in, T] -> [B, C_out, T]; functional calls: at batch 1 module-call overhead is the cost
        n = self.norm
        return mish(F.group_norm(self.conv(x), n.num_groups, n.weight, n.bias, n.eps))


class FiLMResBlock1D(nn.Module):
    """Two conv blocks with FiLM between them and a residual path (1x1 conv when the width changes).

    FiLM: Mish -> Linear(cond_dim, 2 C) gives a per-channel scale and bias, applied to the output of the
    first conv block, so the timestep and the observation modulate every level of the U-Net. The Linear
    lives here; ConditionalUnet1D.condition evaluates every block's at once (one matmul per call).
    """

    def __init__(self, c_in: int, c_out: int, cond_dim: int, kernel_size: int, n_groups: int) -> None:
        super().__init__()
        self.block0 = ConvBlock1D(c_in, c_out, kernel_size, n_groups)
        self.block1 = ConvBlock1D(c_out, c_out, kernel_size, n_groups)
        self.film = nn.Linear(cond_dim, 2 * c_out)  # applied to Mish(cond): [scale, bias]
        self.skip = nn.Conv1d(c_in, c_out, 1) if c_in != c_out else None
        self.c_out = c_out

    def forward(self, x: torch.Tensor, scale: torch.Tensor, bias: torch.Tensor) -> torch.Tensor:
        # x [B, C_in, T], scale and bias [B, C_out, 1] -> [B, C_out, T]
        h = self.block1(torch.addcmul(bias, scale, self.block0(x)))  # FiLM: scale * h + bias
        return h + (x if self.skip is None else self.skip(x))


class ConditionalUnet1D(nn.Module):
    """Predicts the noise in a noisy path, given the diffusion timestep and the observation.

    Levels of widths `down_dims`: each has 2 FiLM residual blocks and, except the last, a stride-2
    downsampling conv (T = 32 -> 16 -> 8 for three levels); 2 residual blocks in the middle; the up path
    concatenates the skip of the level below (as the reference does, the top level's skip is not used),
    applies 2 residual blocks and a ConvTranspose1d x2 upsampling; a last conv block and a 1x1 conv map back
    to `input_dim`. The path length must be divisible by 2 ** (len(down_dims) - 1).

    forward(sample, timestep, cond) is condition(timestep, cond) (the FiLM inputs, independent of the
    sample) followed by denoise(sample, film); DiffusionSampler calls the two apart.
    """

    def __init__(
        self,
        input_dim: int = 2,
        global_cond_dim: int = 26,
        down_dims: Sequence[int] = (256, 512, 1024),
        kernel_size: int = 5,
        n_groups: int = 8,
        step_embed_dim: int = 256,
    ) -> None:
        super().__init__()
        dims = [int(d) for d in down_dims]
        if not dims or min(dims) < 1:
            raise ValueError(f"down_dims must be a non-empty list of positive widths, got {list(down_dims)}")
        if n_groups < 1 or any(d % n_groups for d in dims):
            raise ValueError(f"every width of down_dims {dims} must be divisible by n_groups={n_groups}")
        if kernel_size < 1 or kernel_size % 2 == 0:
            raise ValueError(f"kernel_size must be odd (same-length convs), got {kernel_size}")
        self.input_dim, self.global_cond_dim = int(input_dim), int(global_cond_dim)
        self.down_dims, self.n_levels = tuple(dims), len(dims)
        e = int(step_embed_dim)
        self.step_embed = nn.Sequential(
            SinusoidalEmbedding(e), nn.Linear(e, 4 * e), nn.Mish(), nn.Linear(4 * e, e)
        )  # [B] -> [B, e]
        cond_dim = e + self.global_cond_dim

        def res(c_in: int, c_out: int) -> FiLMResBlock1D:
            return FiLMResBlock1D(c_in, c_out, cond_dim, kernel_size, n_groups)

        self.down = nn.ModuleList()
        c_prev = self.input_dim
        for i, c in enumerate(dims):
            last = i == len(dims) - 1
            down = nn.Identity() if last else nn.Conv1d(c, c, 3, stride=2, padding=1)
            self.down.append(nn.ModuleList([res(c_prev, c), res(c, c), down]))
            c_prev = c
        self.mid = nn.ModuleList([res(dims[-1], dims[-1]), res(dims[-1], dims[-1])])
        self.up = nn.ModuleList()
        for c_skip, c_out in zip(dims[:0:-1], dims[-2::-1], strict=True):  # (1024, 512), (512, 256)
            # input: the level below (c_skip channels) concatenated with its skip (c_skip channels)
            up = nn.ConvTranspose1d(c_out, c_out, 4, stride=2, padding=1)
            self.up.append(nn.ModuleList([res(2 * c_skip, c_out), res(c_out, c_out), up]))
        # columns of condition(): each block's scale then bias, in blocks() order
        self._film_sizes = [blk.c_out for blk in self.blocks() for _ in range(2)]
        self.film_dim = sum(self._film_sizes)
        self.head = nn.Sequential(
            ConvBlock1D(dims[0], dims[0], kernel_size, n_groups), nn.Conv1d(dims[0], input_dim, 1)
        )

    def blocks(self) -> list[FiLMResBlock1D]:
        """Every residual block in evaluation order (the order of the FiLM columns of `condition`)."""
        out = [blk for level in self.down for blk in level[:2]] + list(self.mid)
        return out + [blk for level in self.up for blk in level[:2]]

    def condition(self, timestep: torch.Tensor | float | int, global_cond: torch.Tensor) -> torch.Tensor:
        """FiLM scale and bias of every block: timestep [N] or scalar, global_cond [N, D] -> [N, F, 1].

        Equal to each block applying its own Mish -> Linear to the condition, in one matmul. It does not
        depend on the noisy sample, so a sampler can compute it for all its timesteps in one call.
        """
        n = global_cond.shape[0]
        if global_cond.ndim != 2 or global_cond.shape[1] != self.global_cond_dim:
            raise ValueError(f"global_cond must be [N, {self.global_cond_dim}], got {tuple(global_cond.shape)}")
        t = torch.as_tensor(timestep, device=global_cond.device)
        t = t.expand(n) if t.ndim == 0 else t.reshape(n)  # [N]
        cond = torch.cat((self.step_embed(t).to(global_cond.dtype), global_cond), dim=-1)  # [N, e + D]
        blocks = self.blocks()
        weight = torch.cat([b.film.weight for b in blocks])  # [F, e + D]
        bias = torch.cat([b.film.bias for b in blocks])  # [F]
        return F.linear(mish(cond), weight, bias).unsqueeze(-1)  # [N, F, 1]

    def denoise(self, sample: torch.Tensor, film: torch.Tensor) -> torch.Tensor:
        """The U-Net proper: sample [B, T, input_dim] and film [B, F, 1] (from condition) -> [B, T, input_dim]."""
        if sample.ndim != 3 or sample.shape[-1] != self.input_dim:
            raise ValueError(f"sample must be [B, T, {self.input_dim}], got {tuple(sample.shape)}")
        if sample.shape[1] % (2 ** (self.n_levels - 1)):
            raise ValueError(
                f"path length {sample.shape[1]} is not divisible by 2**{self.n_levels - 1} (the U-Net's levels)"
            )
        if film.ndim != 3 or film.shape[0] != sample.shape[0] or film.shape[1] != self.film_dim:
            raise ValueError(f"film must be [{sample.shape[0]}, {self.film_dim}, 1], got {tuple(film.shape)}")
        films = iter(film.split(self._film_sizes, dim=1))  # scale, bias, scale, ... : one op, all views

        def res(blk: FiLMResBlock1D, h: torch.Tensor) -> torch.Tensor:
            return blk(h, next(films), next(films))

        x = sample.transpose(1, 2)  # [B, input_dim, T]: channels first for Conv1d
        skips = []
        for block_a, block_b, downsample in self.down:
            x = res(block_b, res(block_a, x))
            skips.append(x)
            x = downsample(x)
        for block in self.mid:
            x = res(block, x)
        for block_a, block_b, upsample in self.up:
            x = torch.cat((x, skips.pop()), dim=1)
            x = upsample(res(block_b, res(block_a, x)))
        return self.head(x).transpose(1, 2)  # [B, T, input_dim]

    def forward(
        self, sample: torch.Tensor, timestep: torch.Tensor | float | int, global_cond: torch.Tensor
    ) -> torch.Tensor:
        """sample [B, T, input_dim], timestep [B] or scalar, global_cond [B, global_cond_dim] -> [B, T, input_dim]."""
        if global_cond.shape[0] != sample.shape[0]:
            raise ValueError(
                f"global_cond must be [{sample.shape[0]}, {self.global_cond_dim}], got {tuple(global_cond.shape)}"
            )
        return self.denoise(sample, self.condition(timestep, global_cond))

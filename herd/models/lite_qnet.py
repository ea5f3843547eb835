"""`lite`: a CPU-sized U-Net Q-network: patchify stem, residual levels at 1/s..1/(4s), depth-to-space out."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from herd.models.spatial_qnet import OBS_CHANNELS, SpatialQNet, obs_scale

HEADS = ("shuffle", "bilinear")


class ResBlock(nn.Module):
    """conv3x3-ReLU-conv3x3 + identity, ReLU (no normalisation, as in the reference network)."""

    def __init__(self, ch: int) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(ch, ch, 3, padding=1)
        self.conv2 = nn.Conv2d(ch, ch, 3, padding=1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.relu(x + self.conv2(F.relu(self.conv1(x))))


class LiteQNet(SpatialQNet):
    """Stem: a `stem`-sized stride-`stem` conv (space-to-depth + 1x1, without the slow permute).
    Encoder levels of `widths`: 3x3 stride-2 conv + `blocks` ResBlocks. Decoder: 1x1 projection, nearest
    x2, add the skip. Head: 1x1 to stem**2 channels and pixel-shuffle to 96x96 (`head="shuffle"`: every
    pixel its own Q-value), or 1 channel and a bilinear upsample (`head="bilinear"`)."""

    def __init__(
        self,
        widths: tuple[int, ...] = (16, 32, 64),
        blocks: tuple[int, ...] = (0, 1, 1),
        stem: int = 4,
        head: str = "shuffle",
        in_channels: int = OBS_CHANNELS,
    ) -> None:
        super().__init__()
        widths, blocks, stem = tuple(int(w) for w in widths), tuple(int(b) for b in blocks), int(stem)
        if len(widths) != len(blocks) or not widths:
            raise ValueError(f"widths {widths} and blocks {blocks} must be non-empty and of equal length")
        if head not in HEADS:
            raise ValueError(f"unknown head {head!r}; valid: {HEADS}")
        if 96 % (stem * 2 ** (len(widths) - 1)):
            raise ValueError(f"stem {stem} with {len(widths)} levels does not divide the 96-pixel map")
        self.stem, self.head_kind = stem, head
        self.stem_conv = nn.Conv2d(in_channels, widths[0], stem, stride=stem)
        self.enc = nn.ModuleList()
        for i, (w, b) in enumerate(zip(widths, blocks, strict=True)):
            down = [] if i == 0 else [nn.Conv2d(widths[i - 1], w, 3, stride=2, padding=1), nn.ReLU()]
            self.enc.append(nn.Sequential(*down, *(ResBlock(w) for _ in range(b))))
        self.up = nn.ModuleList(nn.Conv2d(widths[i + 1], widths[i], 1) for i in range(len(widths) - 1))
        self.head = nn.Conv2d(widths[0], stem**2 if head == "shuffle" else 1, 1)
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")
                nn.init.zeros_(m.bias)
        self.head.reset_parameters()  # PyTorch's default, as the reference's head: small initial Q-values

    def q_map(self, obs: torch.Tensor) -> torch.Tensor:
        # The 1/255 is folded into the (tiny) stem weights: no full-resolution float division.
        w = self.stem_conv.weight * obs_scale(obs)
        h = F.relu(F.conv2d(self.as_float(obs), w, self.stem_conv.bias, stride=self.stem))
        skips = []
        for level in self.enc:
            h = level(h)
            skips.append(h)
        for i in range(len(self.up) - 1, -1, -1):
            h = F.relu(F.interpolate(self.up[i](h), scale_factor=2, mode="nearest") + skips[i])
        q = self.head(h)
        if self.head_kind == "shuffle":
            return F.pixel_shuffle(q, self.stem)
        return F.interpolate(q, scale_factor=self.stem, mode="bilinear", align_corners=False)

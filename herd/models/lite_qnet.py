"""`lite`: a CPU-sized U-Net Q-network: space-to-depth in, residual levels at 1/s..1/(4s), depth-to-space out."""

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
    """Pixel-unshuffle by `stem` and a 1x1 conv; encoder levels (3x3 stride-2 conv + ResBlocks) of `widths`;
    decoder: 1x1 projection, nearest x2 and add to the skip; a 1x1 head to stem**2 channels and
    pixel-shuffle back to 96x96 (`head="shuffle"`: every pixel its own Q-value) or 1 channel + bilinear."""

    def __init__(
        self,
        widths: tuple[int, ...] = (32, 32, 64),
        blocks: tuple[int, ...] = (0, 1, 1),
        stem: int = 8,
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
        self.stem_conv = nn.Conv2d(in_channels * stem**2, widths[0], 1)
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

    def q_map(self, obs: torch.Tensor) -> torch.Tensor:
        # Space-to-depth on the raw (uint8) tensor, then fold the 1/255 into the stem weights: the
        # full-resolution float division is the most expensive elementwise op at this size.
        h = F.pixel_unshuffle(obs, self.stem).float()
        h = F.relu(F.conv2d(h, self.stem_conv.weight * obs_scale(obs), self.stem_conv.bias))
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

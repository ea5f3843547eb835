"""The reference SAM Q-network (§8): a BatchNorm-free ResNet-18 trunk at stride 1 after the stem, 1x1 head."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from herd.models.spatial_qnet import OBS_CHANNELS, SpatialQNet

STAGE_CHANNELS = (64, 128, 256, 512)
BLOCKS_PER_STAGE = (2, 2, 2, 2)


def _conv3x3(cin: int, cout: int) -> nn.Conv2d:
    return nn.Conv2d(cin, cout, 3, stride=1, padding=1, bias=False)


class BasicBlock(nn.Module):
    """conv3x3-ReLU-conv3x3 + shortcut, ReLU; no BatchNorm (the reference strips it)."""

    def __init__(self, cin: int, cout: int) -> None:
        super().__init__()
        self.conv1 = _conv3x3(cin, cout)
        self.conv2 = _conv3x3(cout, cout)
        self.downsample = nn.Conv2d(cin, cout, 1, bias=False) if cin != cout else None

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        identity = x if self.downsample is None else self.downsample(x)
        out = F.relu(self.conv1(x))
        return F.relu(self.conv2(out) + identity)


class ResNetTrunk(nn.Module):
    """Stem (7x7/2 conv, ReLU, 3/2 maxpool: 96 -> 24), four stride-1 stages: [B,4,96,96] -> [B,512,24,24]."""

    def __init__(self, in_channels: int = OBS_CHANNELS) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(in_channels, 64, 7, stride=2, padding=3, bias=False)
        self.maxpool = nn.MaxPool2d(3, stride=2, padding=1)
        cin = 64
        stages = []
        for cout, n in zip(STAGE_CHANNELS, BLOCKS_PER_STAGE, strict=True):
            blocks = []
            for _ in range(n):
                blocks.append(BasicBlock(cin, cout))
                cin = cout
            stages.append(nn.Sequential(*blocks))
        self.layer1, self.layer2, self.layer3, self.layer4 = stages
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.maxpool(F.relu(self.conv1(x)))
        return self.layer4(self.layer3(self.layer2(self.layer1(x))))


class ResNetFCN(SpatialQNet):
    """`paper`: ResNet-18 trunk -> 1x1 512->128, x2, 1x1 128->32, x2, 1x1 32->1 (bilinear, align_corners)."""

    def __init__(self, in_channels: int = OBS_CHANNELS) -> None:
        super().__init__()
        self.trunk = ResNetTrunk(in_channels)
        self.head1 = nn.Conv2d(512, 128, 1)
        self.head2 = nn.Conv2d(128, 32, 1)
        self.head3 = nn.Conv2d(32, 1, 1)

    def q_map(self, obs: torch.Tensor) -> torch.Tensor:
        x = self.as_float(obs) / 255 if obs.dtype == torch.uint8 else self.as_float(obs)  # torchvision ToTensor
        x = F.relu(self.head1(self.trunk(x)))
        x = F.interpolate(x, scale_factor=2, mode="bilinear", align_corners=True)
        x = F.relu(self.head2(x))
        x = F.interpolate(x, scale_factor=2, mode="bilinear", align_corners=True)
        return self.head3(x)

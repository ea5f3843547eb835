"""The two spatial Q-networks: I/O contract, the paper net's exact structure, the lite net's reach."""

import pytest
import torch
import torch.nn.functional as F
from torch import nn

from herd.models import QNETS, LiteQNet, ResNetFCN, make_qnet
from herd.models.flops import count_flops, count_params, receptive_field


def _obs(b: int | None, seed: int = 0) -> torch.Tensor:
    shape = (4, 96, 96) if b is None else (b, 4, 96, 96)
    return torch.randint(0, 256, shape, dtype=torch.uint8, generator=torch.Generator().manual_seed(seed))


@pytest.fixture(scope="module")
def paper() -> ResNetFCN:
    torch.manual_seed(0)
    return make_qnet("paper").eval()


@pytest.fixture(scope="module")
def lite() -> LiteQNet:
    torch.manual_seed(0)
    return make_qnet("lite")


def test_make_qnet_names():
    assert set(QNETS) == {"paper", "lite"}
    assert isinstance(make_qnet("lite", widths=(8, 8), blocks=(1, 0)), LiteQNet)
    with pytest.raises(ValueError, match="'lite', 'paper'"):
        make_qnet("resnet50")


@pytest.mark.parametrize("name", ["paper", "lite"])
def test_shapes_batched_and_unbatched(name, paper, lite):
    net = {"paper": paper, "lite": lite}[name]
    obs = _obs(2)
    with torch.no_grad():
        q = net(obs)
        q1 = net(obs[1])
    assert q.shape == (2, 9216) and q.dtype == torch.float32
    assert q1.shape == (9216,)
    torch.testing.assert_close(q1, q[1], rtol=1e-4, atol=1e-4)


@pytest.mark.parametrize("name", ["paper", "lite"])
def test_dtype_handling(name, paper, lite):
    net = {"paper": paper, "lite": lite}[name]
    obs = _obs(None, seed=1)
    with torch.no_grad():
        q_u8 = net(obs)
        q_f = net(obs.float() / 255)  # floats are taken as already scaled to [0, 1]
    torch.testing.assert_close(q_u8, q_f, rtol=1e-4, atol=1e-4)
    with pytest.raises(ValueError, match="dtype"):
        net(obs.long())
    with pytest.raises(ValueError, match=r"\[B,4,96,96\]"):
        net(torch.zeros(1, 3, 96, 96, dtype=torch.uint8))
    with pytest.raises(ValueError, match=r"\[B,4,96,96\]"):
        net(torch.zeros(96, 96, dtype=torch.uint8))


def test_extra_leading_dims(lite):
    obs = _obs(6, seed=5)
    with torch.no_grad():
        q = lite(obs.view(2, 3, 4, 96, 96))  # e.g. a [time, env] rollout
        torch.testing.assert_close(q, lite(obs).view(2, 3, 9216))


def test_flat_index_is_row_major(lite):
    obs = _obs(1, seed=2)
    with torch.no_grad():
        qmap = lite.q_map(obs)
        q = lite(obs)
    assert qmap.shape == (1, 1, 96, 96)
    r, c = 17, 83
    assert q[0, r * 96 + c] == qmap[0, 0, r, c]


# --- paper network (reference §8) -------------------------------------------------------------------

# Standard torchvision-style resnet18 conv parameters, no BN and no fc, with a 3-channel stem:
# stem 7*7*3*64; layer1 4 * 9*64*64; layerN (N>1) 9*cin*c + 9*c*c + cin*c (1x1 downsample) + 2 * 9*c*c.
RESNET18_CONV_PARAMS_RGB = (
    7 * 7 * 3 * 64
    + 4 * 9 * 64 * 64
    + sum(9 * cin * c + 3 * 9 * c * c + cin * c for cin, c in ((64, 128), (128, 256), (256, 512)))
)


def test_paper_resnet18_param_counts(paper):
    assert RESNET18_CONV_PARAMS_RGB == 11_166_912
    trunk = count_params(paper.trunk)
    assert trunk == RESNET18_CONV_PARAMS_RGB + 7 * 7 * 1 * 64  # one more input channel in the stem
    head = (512 * 128 + 128) + (128 * 32 + 32) + (32 + 1)
    assert count_params(paper) == trunk + head == 11_239_873


def test_paper_structure(paper):
    assert not any(isinstance(m, nn.modules.batchnorm._BatchNorm) for m in paper.modules())
    assert not any(isinstance(m, nn.Linear) for m in paper.modules())  # the reference fc is unused
    stem = paper.trunk.conv1
    assert (stem.kernel_size, stem.stride, stem.padding, stem.bias) == ((7, 7), (2, 2), (3, 3), None)
    convs = paper.trunk.named_modules()
    body = [m for name, m in convs if name.startswith("layer") and isinstance(m, nn.Conv2d)]
    assert len(body) == 16 + 3  # 8 blocks x 2 convs, 3 downsamples
    assert all(m.stride == (1, 1) and m.bias is None for m in body)
    heads = (paper.head1, paper.head2, paper.head3)
    assert [(h.in_channels, h.out_channels, h.kernel_size) for h in heads] == [
        (512, 128, (1, 1)),
        (128, 32, (1, 1)),
        (32, 1, (1, 1)),
    ]
    assert all(h.bias is not None for h in heads)
    # kaiming_normal_(fan_out, relu): std = sqrt(2 / (cout * k * k)).
    w = paper.trunk.layer4[1].conv2.weight
    assert abs(w.std().item() / (2 / (512 * 9)) ** 0.5 - 1) < 0.02


def test_paper_features_24x24_and_head(paper):
    obs = _obs(1, seed=3)
    with torch.no_grad():
        feats = paper.trunk(obs.float() / 255)
        assert feats.shape == (1, 512, 24, 24)
        x = F.relu(paper.head1(feats))
        x = F.interpolate(x, size=(48, 48), mode="bilinear", align_corners=True)
        x = F.relu(paper.head2(x))
        x = F.interpolate(x, size=(96, 96), mode="bilinear", align_corners=True)
        expected = paper.head3(x).flatten(1)
        torch.testing.assert_close(paper(obs), expected)


def _conv_flops(hw: int, cin: int, cout: int, k: int) -> int:
    return 2 * hw * hw * cin * cout * k * k


def test_paper_flops_by_hand(paper):
    stages = [(64, 64)] * 4 + [(64, 128), (128, 128), (128, 128), (128, 128)]
    stages += [(128, 256)] + [(256, 256)] * 3 + [(256, 512)] + [(512, 512)] * 3
    hand = _conv_flops(48, 4, 64, 7) + sum(_conv_flops(24, cin, c, 3) for cin, c in stages)
    hand += sum(_conv_flops(24, cin, c, 1) for cin, c in ((64, 128), (128, 256), (256, 512)))
    hand += _conv_flops(24, 512, 128, 1) + _conv_flops(48, 128, 32, 1) + _conv_flops(96, 32, 1, 1)
    assert count_flops(paper) == hand == 13_006_209_024


# --- lite network ------------------------------------------------------------------------------------


def test_lite_gradients_reach_every_parameter(lite):
    lite.zero_grad()
    q = lite(_obs(2, seed=4))
    (q**2).mean().backward()
    for name, p in lite.named_parameters():
        assert p.grad is not None and p.grad.abs().sum() > 0, name
    lite.zero_grad()


def test_lite_receptive_field_covers_the_map(lite):
    assert receptive_field(lite, 48, 48) == 1.0  # the robot's surroundings: the whole map
    # a corner pixel sees a 64x64 window (the 6x6 level's 3x3 convs reach 2 cells): 44 % of the map
    assert receptive_field(lite, 0, 0) == pytest.approx(64 * 64 / 96**2, abs=0.01)
    wide = make_qnet("lite", stem=8, widths=(32, 32, 64))
    assert receptive_field(wide, 0, 0) == 1.0  # the stem-8 variant's 3x3 level is global


def test_lite_is_small():
    net = make_qnet("lite")
    assert count_params(net) < 200_000
    assert count_flops(net) < 20e6  # vs 13 GFLOPs for the paper net


def test_lite_bad_config():
    with pytest.raises(ValueError, match="equal length"):
        LiteQNet(widths=(8, 8), blocks=(1,))
    with pytest.raises(ValueError, match="head"):
        LiteQNet(head="transposed")
    with pytest.raises(ValueError, match="divide"):
        LiteQNet(widths=(8, 8, 8, 8, 8), blocks=(0, 0, 0, 0, 0), stem=8)

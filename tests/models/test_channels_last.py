"""Channels-last Q-networks (run.channels_last): NHWC weights and input, the NCHW net's values and gradients."""

import copy

import pytest
import torch

from herd.models import make_qnet
from herd.training.double_dqn import make_double_dqn, random_batch


def _obs(b: int, seed: int = 0) -> torch.Tensor:
    return torch.randint(0, 256, (b, 4, 96, 96), dtype=torch.uint8, generator=torch.Generator().manual_seed(seed))


@pytest.mark.parametrize("name", ["lite", "paper"])
def test_channels_last_gives_the_nchw_values(name):
    torch.manual_seed(0)
    nchw = make_qnet(name).eval()
    nhwc = copy.deepcopy(nchw).use_channels_last()
    conv = next(m for m in nhwc.modules() if isinstance(m, torch.nn.Conv2d))
    assert conv.weight.is_contiguous(memory_format=torch.channels_last) and not conv.weight.is_contiguous()
    with torch.no_grad():
        obs = _obs(2)
        torch.testing.assert_close(nhwc(obs), nchw(obs), rtol=1e-4, atol=1e-5)
        torch.testing.assert_close(nhwc(obs[0]), nchw(obs[0]), rtol=1e-4, atol=1e-5)  # unbatched, as acting


def test_the_input_is_fed_channels_last_only_when_asked():
    net = make_qnet("lite")
    obs = _obs(3)
    assert not net.as_float(obs).is_contiguous(memory_format=torch.channels_last)
    net.use_channels_last()
    x = net.as_float(obs)
    assert x.dtype == torch.float32 and x.is_contiguous(memory_format=torch.channels_last)
    assert torch.equal(x, obs.float())  # unscaled: the 1/255 stays folded into the stem
    net.use_channels_last(False)
    assert net.stem_conv.weight.is_contiguous() and not net.channels_last


def test_an_update_matches_the_nchw_update_to_float_tolerance():
    torch.manual_seed(0)
    base = make_qnet("lite")
    nets = {"nchw": copy.deepcopy(base), "nhwc": copy.deepcopy(base).use_channels_last()}
    batch = random_batch(8, torch.Generator().manual_seed(1))
    losses, after = {}, {}
    for key, net in nets.items():
        dqn = make_double_dqn(net)
        losses[key] = dqn.update(batch.clone())
        after[key] = {k: v.clone() for k, v in net.state_dict().items()}
    torch.testing.assert_close(losses["nhwc"], losses["nchw"], rtol=1e-4, atol=1e-6)
    for k in after["nchw"]:
        torch.testing.assert_close(after["nhwc"][k], after["nchw"][k], rtol=1e-4, atol=1e-6)


def test_a_channels_last_state_dict_loads_into_an_nchw_net():
    torch.manual_seed(0)
    nhwc = make_qnet("lite").use_channels_last()
    nchw = make_qnet("lite")
    nchw.load_state_dict(nhwc.state_dict())
    with torch.no_grad():
        torch.testing.assert_close(nchw(_obs(1)), nhwc(_obs(1)), rtol=1e-4, atol=1e-5)

"""ConditionalUnet1D: shapes, FiLM conditioning on the observation and the timestep, presets, bad input."""

from pathlib import Path

import pytest
import torch

from herd.models import UNET_PRESETS, ConditionalUnet1D, make_unet

TINY = {"down_dims": (8, 16), "kernel_size": 3, "n_groups": 4, "step_embed_dim": 8}


# 2 OpenMP threads on the shared 2-core machine stall each op under load (seconds per sample); 1 is fast
pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _net(**kw) -> ConditionalUnet1D:
    torch.manual_seed(0)
    return ConditionalUnet1D(**{**TINY, **kw}).eval()


def _randomise_film(net: ConditionalUnet1D) -> None:
    # at init every FiLM is a small random map; make it large so conditioning effects are clear of noise
    with torch.no_grad():
        for m in net.modules():
            if hasattr(m, "film"):
                m.film.weight.normal_(0, 0.5)


@pytest.mark.parametrize("down_dims", [(8,), (8, 16), (8, 16, 32)])
def test_shapes(down_dims):
    net = _net(down_dims=down_dims)
    x, c = torch.randn(3, 32, 2), torch.randn(3, 26)
    assert net(x, torch.tensor([0, 5, 99]), c).shape == (3, 32, 2)
    assert net(x, 7, c).shape == (3, 32, 2)  # scalar timestep broadcast over the batch
    assert net(x, torch.tensor(7), c).shape == (3, 32, 2)
    assert net(x[:1], torch.tensor([3]), c[:1]).shape == (1, 32, 2)


def test_film_conditioning_changes_output():
    net = _net()
    _randomise_film(net)
    x, c = torch.randn(2, 32, 2), torch.randn(2, 26)
    with torch.no_grad():
        base = net(x, 10, c)
        c2 = c.clone()
        c2[:, 24:] += 1.0  # another goal only
        assert (net(x, 10, c2) - base).abs().max() > 1e-3
        assert (net(x, 60, c) - base).abs().max() > 1e-3  # the timestep too
        assert torch.equal(net(x, 10, c), base)  # and nothing else (deterministic)
    # rows are independent: changing row 1's condition leaves row 0
    c3 = c.clone()
    c3[1] += 1.0
    with torch.no_grad():
        assert torch.allclose(net(x, 10, c3)[0], base[0], atol=1e-6)


def test_condition_reaches_output_through_gradients():
    net = _net()
    c = torch.randn(2, 26, requires_grad=True)
    net(torch.randn(2, 32, 2), 5, c).sum().backward()
    assert (c.grad.abs().sum(0) > 0).all()  # every one of the 26 condition numbers matters


def test_paper_preset_matches_reference_widths():
    assert UNET_PRESETS["paper"] == {
        "down_dims": (256, 512, 1024),
        "kernel_size": 5,
        "n_groups": 8,
        "step_embed_dim": 256,
    }
    net = make_unet("paper")
    assert net.step_embed[1].in_features == 256 and net.step_embed[1].out_features == 1024
    assert net.down[0][0].film.in_features == 256 + 26  # FiLM from the 282-dim condition
    assert net.up[0][0].block0.conv.in_channels == 2048  # skip concatenation at the bottom


def test_make_unet_overrides_and_errors():
    assert make_unet("lite", down_dims=(8, 16), n_groups=4).down_dims == (8, 16)
    assert make_unet(None, **TINY).down_dims == (8, 16)
    with pytest.raises(ValueError, match="unknown diffusion preset"):
        make_unet("huge")
    with pytest.raises(ValueError, match="divisible by n_groups"):
        ConditionalUnet1D(down_dims=(12, 16), n_groups=8)
    with pytest.raises(ValueError, match="odd"):
        ConditionalUnet1D(**{**TINY, "kernel_size": 4})


def test_bad_inputs():
    net = _net(down_dims=(8, 16, 32))
    with pytest.raises(ValueError, match="divisible"):
        net(torch.randn(1, 30, 2), 1, torch.randn(1, 26))
    with pytest.raises(ValueError, match="global_cond"):
        net(torch.randn(1, 32, 2), 1, torch.randn(1, 25))
    with pytest.raises(ValueError, match="sample"):
        net(torch.randn(1, 32, 3), 1, torch.randn(1, 26))


@pytest.mark.parametrize("name", ["lite", "paper"])
def test_config_group_matches_presets(name):
    from omegaconf import OmegaConf

    cfg = OmegaConf.load(Path(__file__).resolve().parents[2] / "conf" / "diffusion" / f"{name}.yaml")
    assert cfg.name == name and cfg.sampler == "ddim" and cfg.inference_steps == 15 and cfg.train_steps == 100
    kw = OmegaConf.to_container(cfg.kwargs)
    net = make_unet(name, **kw)
    assert net.down_dims == tuple(UNET_PRESETS[name]["down_dims"])
    assert {k: (tuple(v) if isinstance(v, list) else v) for k, v in kw.items() if k in UNET_PRESETS[name]} == {
        k: v for k, v in UNET_PRESETS[name].items()
    }

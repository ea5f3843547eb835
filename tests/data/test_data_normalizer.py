"""The limits normaliser: training range to [-1, 1], its inverse, and its saved form."""

from __future__ import annotations

import pytest
import torch

from herd.data.normalizer import DemoNormalizer, LimitsNormalizer


def test_training_range_maps_onto_minus_one_to_one_and_back():
    g = torch.Generator().manual_seed(0)
    x = torch.randn(500, 32, 2, generator=g) * torch.tensor([3.0, 0.5]) + torch.tensor([1.0, -2.0])
    norm = LimitsNormalizer.fit(x)
    y = norm.normalize(x)
    flat = y.reshape(-1, 2)
    torch.testing.assert_close(flat.min(0).values, torch.full((2,), -1.0))
    torch.testing.assert_close(flat.max(0).values, torch.full((2,), 1.0))
    torch.testing.assert_close(norm.unnormalize(y), x, atol=1e-5, rtol=1e-5)


def test_a_constant_dimension_is_shifted_to_zero_not_divided_by_zero():
    x = torch.stack([torch.linspace(-1, 5, 50), torch.full((50,), 4.75)], dim=1)
    norm = LimitsNormalizer.fit(x)
    y = norm.normalize(x)
    assert torch.isfinite(y).all() and torch.allclose(y[:, 1], torch.zeros(50))
    assert norm.scale[1] == 1.0
    torch.testing.assert_close(norm.unnormalize(y), x)


def test_bad_fits_and_shapes_are_refused():
    with pytest.raises(ValueError):
        LimitsNormalizer.fit(torch.empty(0, 3))
    with pytest.raises(ValueError):
        LimitsNormalizer.fit(torch.tensor([[float("nan"), 1.0]]))
    with pytest.raises(ValueError, match="dimensions"):
        LimitsNormalizer.fit(torch.randn(10, 3)).normalize(torch.randn(4, 2))


def _fitted() -> DemoNormalizer:
    g = torch.Generator().manual_seed(1)
    return DemoNormalizer.fit(
        {
            "state": torch.randn(40, 24, generator=g),
            "goal": torch.rand(40, 2, generator=g) * 10 - 5,
            "waypoints": torch.rand(40, 32, 2, generator=g) * 8 - 4,
        }
    )


def test_save_load_and_state_dict_round_trip(tmp_path):
    norm = _fitted()
    batch = {"state": torch.randn(3, 24), "goal": torch.randn(3, 2), "waypoints": torch.randn(3, 32, 2), "x": 1}
    want = norm.normalize(batch)
    assert want["x"] == 1  # unknown keys pass through
    norm.save(tmp_path / "normalizer.pt")
    loaded = DemoNormalizer.load(tmp_path / "normalizer.pt")
    rebuilt = DemoNormalizer.from_state_dict(norm.state_dict())
    for other in (loaded, rebuilt):
        got = other.normalize(batch)
        for k in ("state", "goal", "waypoints"):
            torch.testing.assert_close(got[k], want[k], rtol=0, atol=0)
    back = loaded.unnormalize(want)
    torch.testing.assert_close(back["waypoints"], batch["waypoints"], atol=1e-5, rtol=1e-5)


def test_it_rides_along_in_a_model_state_dict():
    model = torch.nn.Module()
    model.net = torch.nn.Linear(2, 2)
    model.normalizer = _fitted()
    fresh = torch.nn.Module()
    fresh.net = torch.nn.Linear(2, 2)
    fresh.normalizer = DemoNormalizer({"state": 24, "goal": 2, "waypoints": 2})
    fresh.load_state_dict(model.state_dict())
    x = torch.randn(5, 2)
    torch.testing.assert_close(fresh.normalizer["goal"].normalize(x), model.normalizer["goal"].normalize(x))

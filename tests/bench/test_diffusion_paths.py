"""The diffusion path bench on a tiny untrained model: paired drives with the result keys, endpoints on the goal."""

import numpy as np
import torch

from herd.bench.diffusion_paths import held_out_rooms, summarise_rooms
from herd.data.normalizer import DemoNormalizer
from herd.models import make_unet
from herd.policies.diffusion_path import DiffusionPathPolicy


def _policy() -> DiffusionPathPolicy:
    g = torch.Generator().manual_seed(0)
    norm = DemoNormalizer.fit(
        {
            "state": torch.rand(64, 24, generator=g) * 10 - 5,
            "goal": torch.rand(64, 2, generator=g) * 10 - 5,
            "waypoints": torch.rand(64, 32, 2, generator=g) * 10 - 5,
        }
    )
    torch.manual_seed(0)
    return DiffusionPathPolicy(make_unet("lite", down_dims=[8, 16], step_embed_dim=8).eval(), norm)


def test_two_goals_paired_with_the_shortest_path() -> None:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        rows, shown = held_out_rooms(_policy(), rooms=1, per_room=2, seed=0, pictures=1)
    finally:
        torch.set_num_threads(threads)
    assert len(rows) == 2 and len(shown) == 1
    for row in rows:
        assert row["end_goal_error"] < 1e-5  # float32 sampling of a float64 goal
    item = shown[0]
    assert np.array_equal(item["path"][-1], item["raw"][-1])  # feasibility keeps the sampled endpoint
    summary = summarise_rooms(rows)
    for key in (
        "reached_rate",
        "reached_rate_shortest",
        "boxes_disturbed_mean",
        "boxes_disturbed_mean_shortest",
        "collisions",
        "collisions_any",
        "collisions_shortest",
        "length_ratio_driven_total",
        "end_goal_error_max",
    ):
        assert key in summary
    assert summary["goals"] == 2


def test_wander_and_box_progress_are_measured() -> None:
    rows, _ = held_out_rooms(_policy(), rooms=1, per_room=2, seed=1)
    summary = summarise_rooms(rows)
    for row in rows:  # a path from the start to the goal is no shorter than the straight line between them
        assert row["raw_length"] >= row["straight"] - 1e-6
    assert summary["raw_over_straight_mean"] >= 1.0 - 1e-9
    assert summary["box_progress_per_goal"] == np.mean([r["progress"] for r in rows])
    assert 0.0 <= summary["share_useful"] <= 1.0 and 0.0 <= summary["share_backward"] <= 1.0

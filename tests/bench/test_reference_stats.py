"""herd.bench.reference_stats: statistic definitions against a hand-run loop, SE/verdict arithmetic, parsing."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from herd.bench import reference_stats as rs
from herd.world.world import BoxDeliveryWorld

# Channel-0 uint8 values written out from HERD_REFERENCE.md section 5 (v/8 * 255, truncated), not from herd.
OBSTACLE, FLOOR, RECEPTACLE, BOX, ROBOT = 0, 31, 95, 127, 159


def _hand_obs(obs: np.ndarray) -> dict[str, float]:
    c0 = obs[0]
    return {
        "obstacle": np.mean(c0 == OBSTACLE),
        "floor": np.mean(c0 == FLOOR),
        "receptacle": np.mean(c0 == RECEPTACLE),
        "box": np.mean(c0 == BOX),
        "robot": np.mean(c0 == ROBOT),
        "ch2_mean": obs[2].astype(np.float64).mean(),
        "ch3_mean": obs[3].astype(np.float64).mean(),
        "ch1_sum": float((obs[1] > 0).sum()),
    }


def _hand_loop(layout: str, seed: int, steps: int, overrides: dict) -> dict[str, dict[str, list[float]]]:
    """The protocol written out step by step, with each statistic computed inline."""
    world = BoxDeliveryWorld({"layout": layout, **overrides}, seed=seed)
    out = {"step": {}, "obs": {}, "reset_obs": {}}

    def add(group: str, stats: dict[str, float]) -> None:
        for k, v in stats.items():
            out[group].setdefault(k, []).append(float(v))

    add("reset_obs", _hand_obs(world.reset()["observation"]))
    for a in np.random.default_rng(seed).integers(0, 9216, size=steps):
        r = world.step(int(a))
        add(
            "step",
            {
                "dist": r.robot_distance,
                "reward": r.reward,
                "collision": 1.0 if r.collision else 0.0,
                "nonmove": 1.0 if r.robot_distance < 0.05 else 0.0,
                "delivered": r.boxes_delivered,
                "box_disp": r.box_displacement,
                "box_moved": 1.0 if r.max_box_displacement > 0.01 else 0.0,
                "teleports": r.teleports,
            },
        )
        if r.terminated or r.truncated:
            add("reset_obs", _hand_obs(world.reset()["observation"]))
        else:
            add("obs", _hand_obs(r.obs["observation"]))
    return out


def test_statistics_match_a_hand_run_loop() -> None:
    # a short inactivity cutoff makes episodes end, so the obs / reset_obs split is exercised too
    seeds, steps, overrides = [1, 2], 14, {"inactivity_cutoff": 5}
    got = rs.measure("small_empty", seeds, steps, overrides)
    hands = [_hand_loop("small_empty", s, steps, overrides) for s in seeds]
    assert got["episodes_ended"] == sum(len(h["reset_obs"]["robot"]) - 1 for h in hands) >= 2
    assert got["obs"]["robot"]["n"] + got["episodes_ended"] == len(seeds) * steps
    assert got["reset_obs"]["robot"]["n"] == len(seeds) + got["episodes_ended"]
    for group in ("step", "obs", "reset_obs"):
        for key in hands[0][group]:
            pooled = [v for h in hands for v in h[group][key]]
            assert got[group][key]["mean"] == pytest.approx(np.mean(pooled), abs=1e-12), (group, key)
            assert got[group][key]["n"] == len(pooled)
            per_seed = [np.mean(h[group][key]) for h in hands]
            assert got[f"{group}_per_seed_mean"][key] == pytest.approx(per_seed, abs=1e-12), (group, key)
    # the class mapping is right: one observation lands in the reference's ranges
    assert got["reset_obs"]["ch1_sum"]["mean"] == 112
    assert 0.005 < got["obs"]["robot"]["mean"] < 0.009
    assert 0.4 < got["obs"]["obstacle"]["mean"] < 0.8
    assert sum(got["obs"][k]["mean"] for k in ("obstacle", "floor", "receptacle", "box", "robot")) == pytest.approx(1)


def test_step_thresholds_at_their_edges() -> None:
    # the short runs above rarely land near a threshold: pin each one on a real StepResult, edited
    world = BoxDeliveryWorld({"layout": "small_empty"}, seed=1)
    world.reset()
    r = world.step(0)
    for dist, nonmove in ((0.049, 1.0), (0.051, 0.0)):
        assert rs.step_stats(dataclasses.replace(r, robot_distance=dist))["nonmove"] == nonmove
    for moved, flag in ((0.009, 0.0), (0.011, 1.0)):
        assert rs.step_stats(dataclasses.replace(r, max_box_displacement=moved))["box_moved"] == flag
    got = rs.step_stats(dataclasses.replace(r, collision=True, teleports=3, box_displacement=0.7, boxes_delivered=2))
    assert (got["collision"], got["teleports"], got["box_disp"], got["delivered"]) == (1.0, 3.0, 0.7, 2.0)
    edited = dataclasses.replace(r, reward_terms={**r.reward_terms, "non_movement": -0.25})
    assert rs.step_stats(edited)["nonmove_reward"] == 1.0


def test_cluster_se_and_verdicts() -> None:
    assert rs.cluster_se([1.0, 2.0, 3.0]) == pytest.approx(1 / math.sqrt(3))
    assert math.isnan(rs.cluster_se([1.0]))
    c = rs.compare(1.0, 0.1, 0.5, 0.1)  # z = 0.5 / 0.1414 = 3.54, rel +100 %: ok by z
    assert c["diff"] == pytest.approx(0.5) and c["z"] == pytest.approx(0.5 / math.sqrt(0.02))
    assert c["rel"] == pytest.approx(1.0) and c["verdict"] == "ok"
    assert rs.compare(1.0, 0.05, 0.5, 0.05)["verdict"] == "OUT"  # z 7.1, rel +100 %
    c = rs.compare(1.05, 0.001, 1.0, 0.001)  # z 35, but rel +5 %: ok by rel
    assert c["z"] > 4 and c["rel"] == pytest.approx(0.05) and c["verdict"] == "ok"
    c = rs.compare(-0.9, 0.01, -1.0, 0.01)  # rel is relative to |reference|
    assert c["rel"] == pytest.approx(0.1) and c["verdict"] == "ok"
    assert rs.compare(112.0, 0.0, 112.0, 0.0) == {"diff": 0.0, "z": 0.0, "rel": 0.0, "verdict": "ok"}
    assert rs.compare(113.0, 0.0, 112.0, 0.0)["verdict"] == "ok"  # infinite z, rel < 1 %
    assert rs.compare(0.5, 0.0, 0.0, 0.0)["verdict"] == "OUT"


def test_comparison_rows_use_per_seed_se_for_steps_and_pooled_std_for_obs() -> None:
    herd = {
        "step": {"dist": {"mean": 2.0}, "teleports": {"mean": 0.004}},
        "step_per_seed_mean": {"dist": [1.0, 3.0], "teleports": [0.002, 0.006]},
        "obs": {"robot": {"mean": 0.007}},
        "obs_per_seed_mean": {"robot": [0.006, 0.008]},
        "reset_obs": {},
        "reset_obs_per_seed_mean": {},
    }
    ref = {
        "seeds": [1, 2, 3, 4],
        "step": {"dist": {"mean": 1.0, "std": 9.0, "n": 400}},
        "step_per_seed_mean": {"dist": [0.0, 1.0, 1.0, 2.0]},
        "obs": {"robot": {"mean": 0.007, "std": 0.002, "n": 400}},
        "reset_obs": {},
    }
    rows = {r["stat"]: r for r in rs.comparison_rows(herd, ref)}
    assert rows["dist"]["herd_se"] == pytest.approx(1.0)  # std([1, 3], ddof=1) / sqrt 2
    assert rows["dist"]["ref_se"] == pytest.approx(np.std([0, 1, 1, 2], ddof=1) / 2)  # not the pooled std 9
    assert rows["robot"]["ref_se"] == pytest.approx(0.002 / 2)  # pooled std / sqrt(4 seeds)
    assert rows["teleports"]["herd"] == pytest.approx(4.0) and rows["teleports"]["ref"] is None  # per 1,000 steps


def test_parse_seeds() -> None:
    assert rs.parse_seeds("1-10") == list(range(1, 11))
    assert rs.parse_seeds("11-20") == list(range(11, 21))
    assert rs.parse_seeds("1,2,3") == [1, 2, 3]
    assert rs.parse_seeds("1-3,7") == [1, 2, 3, 7]
    for bad in ("3-1", "a", "1,1", "", "-1", "1-"):
        with pytest.raises(ValueError, match="seed spec"):
            rs.parse_seeds(bad)


def test_parse_overrides() -> None:
    got = rs.parse_overrides(["physics.collision_flag=any", "physics.dt=0.01", "controller.stop_rule=paper"])
    assert got == {"physics": {"collision_flag": "any", "dt": 0.01}, "controller": {"stop_rule": "paper"}}
    with pytest.raises(ValueError, match="KEY=VALUE"):
        rs.parse_overrides(["physics.dt"])


def test_unknown_layout_and_missing_reference_are_clear_errors(capsys, tmp_path) -> None:
    with pytest.raises(ValueError, match="unknown layout 'nope'"):
        rs.measure("nope", [1], 1)
    with pytest.raises(SystemExit):
        rs.main(["--layout", "nope"])
    assert "unknown layout 'nope'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        rs.main(["--layout", "small_empty", "--reference", str(tmp_path / "missing.jsonl")])
    assert "missing.jsonl not found" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        rs.main(["--steps", "0"])
    assert "--steps must be at least 1" in capsys.readouterr().err


def test_the_default_reference_file_is_shipped_and_covers_the_four_layouts():
    """The command's default input lives in the repository, not beside it (a fresh clone runs it)."""
    from pathlib import Path

    root = Path(rs.__file__).resolve().parents[2]
    assert rs.DEFAULT_REFERENCE.is_relative_to(root) and rs.DEFAULT_REFERENCE.is_file()
    assert set(rs.REFERENCE_LAYOUTS) <= set(rs.load_reference(rs.DEFAULT_REFERENCE))

"""Side experiments' rows read each training seed's evaluations and carry the seeds' spread into differences."""

import csv
import json
from pathlib import Path

import pytest

from herd.evaluation.seed_rows import (
    comparison_report,
    difference_lines,
    qnet_label,
    read_rows,
    run_lines,
    schedule_lines,
    seed_values,
    table_lines,
)

FIELDS = ("layout", "boxes", "steps", "distance", "odometry", "stall_steps", "near_goal_steps", "reward_collision")


LITE = {"name": "lite", "kwargs": {"stem": 4, "widths": [16, 32, 64], "blocks": [0, 1, 1], "head": "shuffle"}}


def fake_run(
    root: Path, name: str, distances: dict[str, list[float]], sampler: str | None = "ddim", qnet: dict = LITE
) -> Path:
    """A shipped run folder with a best checkpoint's config and one evaluation of episodes per room."""
    run = root / name
    (run / "checkpoints" / "best").mkdir(parents=True)
    config = {"reward": {"collision": -0.25}, "qnet": qnet}
    if sampler is not None:  # a SAM run's config has no diffusion low level
        config["diffusion"] = {"sampler": sampler}
    (run / "checkpoints" / "best" / "config.json").write_text(json.dumps(config))
    (run / "eval" / "best_step_00001000").mkdir(parents=True)
    with open(run / "eval" / "best_step_00001000" / "episodes.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, FIELDS)
        writer.writeheader()
        for layout, values in distances.items():
            for d in values:
                writer.writerow(
                    dict(
                        layout=layout,
                        boxes=10,
                        steps=20,
                        distance=d,
                        odometry=1.25 * d,
                        stall_steps=0,
                        near_goal_steps=1,
                        reward_collision=0,
                    )
                )
    return run


def test_a_seed_is_the_mean_of_its_episodes_per_room(tmp_path):
    run = fake_run(tmp_path, "herd_seed0", {"small_empty": [100.0, 120.0], "large_columns": [400.0]})
    values = seed_values(run)
    assert values["small_empty"]["distance"] == pytest.approx(110.0)
    assert values["small_empty"]["odometry"] == pytest.approx(137.5)
    assert values["small_empty"]["steps per box"] == pytest.approx(2.0)
    assert values["large_columns"]["episodes"] == 1


def test_a_run_never_evaluated_names_what_is_missing(tmp_path):
    run = fake_run(tmp_path, "herd_seed0", {"small_empty": [100.0]})
    (run / "eval" / "best_step_00001000" / "episodes.csv").unlink()
    with pytest.raises(FileNotFoundError, match="no eval/best_step_"):
        seed_values(run)


def test_differences_carry_both_rows_seed_errors_and_say_when_inside_the_spread(tmp_path):
    rooms = ("small_empty", "small_columns", "large_columns", "large_divider")
    base = [fake_run(tmp_path / "a", f"s{s}", {r: [200.0 + 10 * s] for r in rooms}) for s in (0, 1)]
    far = [fake_run(tmp_path / "b", f"s{s}", {r: [100.0 + 10 * s] for r in rooms}) for s in (0, 1)]
    near = [fake_run(tmp_path / "c", f"s{s}", {r: [205.0 + 10 * s] for r in rooms}) for s in (0, 1)]
    values = read_rows({"base": base, "far": far, "near": near})
    far_lines = difference_lines(values, "far", "base", ["distance"])
    near_lines = difference_lines(values, "near", "base", ["distance"])
    assert far_lines[2] == "| SmallEmpty | -100.0 ± 7.1 |"  # SE 5 per row, sqrt(2) * 5 together
    assert near_lines[2] == "| SmallEmpty | +5.0 ± 7.1 (inside the spread) |"
    table = table_lines(values)
    assert "| SmallEmpty | far | 2 | 10.00 ± 0.00 | 105.0 ± 5.0 |" in "\n".join(table)
    assert "| SmallEmpty | the paper's HeRD | | 10.00 | 115 | | | |" in table


def test_each_run_names_its_q_network_so_a_wider_one_is_told_apart(tmp_path):
    wide = {"name": "lite", "kwargs": {"stem": 4, "widths": [32, 64, 64], "blocks": [1, 1, 1]}}
    assert qnet_label(LITE) == "lite 16/32/64 (0/1/1 blocks)"
    assert qnet_label({"name": "paper", "kwargs": {}}) == "paper"
    runs = {"default": [fake_run(tmp_path, "a", {"small_empty": [1.0]})]}
    runs["wide"] = [fake_run(tmp_path, "b", {"small_empty": [1.0]}, qnet=wide)]
    lines = run_lines(read_rows(runs))
    assert lines[0] == "- default: `a`, sampler ddim, Q-network lite 16/32/64 (0/1/1 blocks), [1] episodes per room"
    assert "Q-network lite 32/64/64 (1/1/1 blocks)" in lines[1]


def test_schedule_lines_say_how_far_a_run_trained_and_where_its_best_checkpoint_is(tmp_path):
    run = fake_run(tmp_path, "wide_seed0", {"small_empty": [1.0]})
    (run / "wall_clock.json").write_text(json.dumps({"run": "wide_seed0", "env_steps": 44213, "wall_minutes": 88}))
    (run / "checkpoints" / "best" / "score.json").write_text(json.dumps({"step": 40102.0, "score": 14.9}))
    assert schedule_lines({"wide": [run]}) == [
        "- wide: `wide_seed0` trained to step 44,213 in 88 min; best checkpoint at 40,102"
    ]


def test_a_comparison_report_holds_what_was_read_the_table_and_the_difference_in_that_order(tmp_path):
    rooms = ("small_empty", "small_columns", "large_columns", "large_divider")
    rows = {"base": [fake_run(tmp_path / "a", "s0", {r: [200.0] for r in rooms})]}
    rows["wide"] = [fake_run(tmp_path / "b", "w0", {r: [150.0] for r in rooms})]
    for run in (*rows["base"], *rows["wide"]):
        (run / "wall_clock.json").write_text(json.dumps({"env_steps": 41300, "wall_minutes": 92}))
        (run / "checkpoints" / "best" / "score.json").write_text(json.dumps({"step": 40258}))
    report = comparison_report("T", "python c.py", rows, difference=("wide", "base", "wide − base", ["distance"]))
    lines = report.splitlines()
    assert lines[:3] == ["# T", "", "`python c.py`"]
    order = [
        lines.index(x)
        for x in (
            "- base: `s0` trained to step 41,300 in 92 min; best checkpoint at 40,258",
            "| SmallEmpty | wide | 1 | 10.00 | 150.0 | 187.5 | 2.0 | 7.50 |",
            "## wide − base",
            "| SmallEmpty | -50.0 |",
        )
    ]
    assert order == sorted(order)
    no_schedule = comparison_report("T", "python c.py", rows, schedule=False)
    assert "trained to step" not in no_schedule and "## " not in no_schedule.replace("# T", "")


def test_a_run_without_a_low_level_reads_as_sampler_none(tmp_path):
    run = fake_run(tmp_path, "sam_small_empty_seed0", {"small_empty": [100.0]}, sampler=None)
    assert seed_values(run)["small_empty"]["sampler"] == "none"

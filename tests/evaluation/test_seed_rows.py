"""Side experiments' rows read each training seed's evaluations and carry the seeds' spread into differences."""

import csv
import json
from pathlib import Path

import pytest

from herd.evaluation.seed_rows import difference_lines, read_rows, seed_values, table_lines

FIELDS = ("layout", "boxes", "steps", "distance", "odometry", "stall_steps", "near_goal_steps", "reward_collision")


def fake_run(root: Path, name: str, distances: dict[str, list[float]], sampler: str = "ddim") -> Path:
    """A shipped run folder with a best checkpoint's config and one evaluation of episodes per room."""
    run = root / name
    (run / "checkpoints" / "best").mkdir(parents=True)
    config = {"reward": {"collision": -0.25}, "diffusion": {"sampler": sampler}}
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

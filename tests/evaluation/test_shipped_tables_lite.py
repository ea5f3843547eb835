"""The checkpoints behind experiments/tables_lite still load and play what the committed tables recorded.

Each SAM checkpoint replays its first test episode of eval seed 1 (the rows in its `episodes.csv`); the
HeRD checkpoint, whose whole episodes replay only on CPUs with the recording's float kernels
(herd.evaluation.trace), is held to a trace of its first steps in a large room.
"""

import csv
import json
from pathlib import Path

import pytest

from herd.evaluate import evaluate
from herd.evaluation.trace import trace_first_steps, trace_mismatches

RUNS = Path(__file__).resolve().parents[2] / "experiments" / "tables_lite" / "runs"
# every SAM run whose network is still in the tree (the ones a lite-60k run superseded left it:
# tables_lite/README.md); a large-room episode takes up to about 90 s to replay here, so those are `slow`
# (the small rooms test the same path)
SAM_RUNS = [
    pytest.param(p.name, marks=pytest.mark.slow) if "_large_" in p.name else p.name
    for p in sorted(RUNS.glob("sam_*_seed*"))
    if (p / "checkpoints" / "best" / "state.pt").exists()
]


def test_the_small_room_sam_networks_stay_in_the_tree():
    """test_ship and the fast replays below rely on them; retiring them would silently empty this file."""
    assert {"sam_small_empty_seed0", "sam_small_empty_seed1"} <= {
        p if isinstance(p, str) else p.values[0] for p in SAM_RUNS
    }


def _held_eval(run: Path) -> Path:
    """The run's committed evaluation of `best` on the protocol's eval seed 1 (the plain folder name)."""
    found = sorted(p for p in (run / "eval").glob("best_step_*") if "+" not in p.name)
    assert len(found) == 1, f"{run}: expected one eval-seed-1 evaluation of best, found {found}"
    return found[0]


@pytest.mark.parametrize("name", SAM_RUNS)
def test_a_shipped_sam_checkpoint_replays_its_first_recorded_episode(name, tmp_path):
    run = RUNS / name
    recorded = next(csv.DictReader((_held_eval(run) / "episodes.csv").open()))
    summary = evaluate(run / "checkpoints" / "best", episodes=1, videos=0, out_dir=tmp_path, progress=False)
    (stats,) = summary["dqn"].values()
    assert stats["boxes_mean"] == int(recorded["boxes"])
    assert stats["steps_mean"] == int(recorded["steps"])
    assert stats["distance_mean"] == pytest.approx(float(recorded["distance"]), abs=1e-3)


def test_the_shipped_herd_checkpoint_replays_its_first_recorded_steps():
    run = RUNS / "herd_seed0"
    recorded = json.loads((run / "first_steps_large_columns_seed1.json").read_text())
    assert any("waypoints" in row for row in recorded), "the trace must hold diffusion steps"
    replayed = trace_first_steps(run / "checkpoints" / "best", steps=len(recorded), layout="large_columns")
    assert trace_mismatches(replayed, recorded) == []

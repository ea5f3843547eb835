"""Every shipped SAM network of the tables (lite-20k and lite-60k) still plays what its tables recorded.

Each replays its first test episode of eval seed 1 (the first row of its committed `episodes.csv`). A
large-room episode takes up to about 90 s to replay here, so those are `slow`; the small rooms test the
same path. The lite-20k networks that a lite-60k run superseded left the tree (tables_lite/README.md).
"""

import csv
from pathlib import Path

import pytest

from herd.evaluate import evaluate

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
RUNS = [
    run
    for table in ("tables_lite", "tables_60k")
    for run in sorted((EXPERIMENTS / table / "runs").glob("sam_*_seed*"))
    if (run / "checkpoints" / "best" / "state.pt").exists()
]
SAM_RUNS = [
    pytest.param(
        run, marks=[pytest.mark.slow] if "_large_" in run.name else [], id=f"{run.parent.parent.name}/{run.name}"
    )
    for run in RUNS
]


def test_small_room_sam_networks_stay_in_the_tree():
    """The default suite replays only small rooms; retiring all of them would leave it replaying none."""
    assert sum("_small_" in run.name for run in RUNS) >= 2


def _held_eval(run: Path) -> Path:
    """The run's committed evaluation of `best` on the protocol's eval seed 1 (the plain folder name)."""
    found = sorted(p for p in (run / "eval").glob("best_step_*") if "+" not in p.name)
    assert len(found) == 1, f"{run}: expected one eval-seed-1 evaluation of best, found {found}"
    return found[0]


@pytest.mark.parametrize("run", SAM_RUNS)
def test_a_shipped_sam_checkpoint_replays_its_first_recorded_episode(run, tmp_path):
    recorded = next(csv.DictReader((_held_eval(run) / "episodes.csv").open()))
    summary = evaluate(run / "checkpoints" / "best", episodes=1, videos=0, out_dir=tmp_path, progress=False)
    (stats,) = summary["dqn"].values()
    assert stats["boxes_mean"] == int(recorded["boxes"])
    assert stats["steps_mean"] == int(recorded["steps"])
    assert stats["distance_mean"] == pytest.approx(float(recorded["distance"]), abs=1e-3)

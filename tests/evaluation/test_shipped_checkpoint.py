"""The SAM checkpoint shipped in experiments/ still loads and replays its recorded first test episode.

A renamed parameter, a changed network default or a world change that alters the policy's episode
fails here instead of silently breaking the committed tables. The shipped HeRD networks are held to their
first steps in test_shipped_herd_trace.py.
"""

import csv
from pathlib import Path

import pytest

from herd.evaluate import evaluate

SHIPPED = Path(__file__).resolve().parents[2] / "experiments" / "sam_small_empty" / "seed0"


def test_the_shipped_best_checkpoint_replays_its_first_recorded_episode(tmp_path):
    recorded = next(csv.DictReader((SHIPPED / "eval_best" / "episodes.csv").open()))
    summary = evaluate(SHIPPED / "checkpoint_best", episodes=1, videos=0, out_dir=tmp_path, progress=False)
    stats = summary["dqn"]["small_empty"]
    assert stats["boxes_mean"] == int(recorded["boxes"])
    assert stats["steps_mean"] == int(recorded["steps"])
    assert stats["distance_mean"] == pytest.approx(float(recorded["distance"]), abs=1e-3)

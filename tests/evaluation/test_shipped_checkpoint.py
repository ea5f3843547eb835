"""The SAM checkpoint shipped in experiments/ still loads and replays its recorded first test episode.

A renamed parameter, a changed network default or a world change that alters the policy's episode
fails here instead of silently breaking the committed tables.
"""

import csv
import json
from pathlib import Path

import pytest

from herd.evaluate import evaluate
from herd.evaluation.trace import trace_first_steps, trace_mismatches

SHIPPED = Path(__file__).resolve().parents[2] / "experiments" / "sam_small_empty" / "seed0"


def test_the_shipped_best_checkpoint_replays_its_first_recorded_episode(tmp_path):
    recorded = next(csv.DictReader((SHIPPED / "eval_best" / "episodes.csv").open()))
    summary = evaluate(SHIPPED / "checkpoint_best", episodes=1, videos=0, out_dir=tmp_path, progress=False)
    stats = summary["dqn"]["small_empty"]
    assert stats["boxes_mean"] == int(recorded["boxes"])
    assert stats["steps_mean"] == int(recorded["steps"])
    assert stats["distance_mean"] == pytest.approx(float(recorded["distance"]), abs=1e-3)


HERD = Path(__file__).resolve().parents[2] / "experiments" / "herd_small_empty" / "herd"


def test_the_shipped_herd_checkpoint_replays_its_first_recorded_steps():
    """The hierarchical policy end to end (Q-network, router, diffusion sampling, feasibility), step by step.

    Not the whole episode: that replays only on CPUs with the recording's float kernels (herd.evaluation.trace).
    """
    recorded = json.loads((HERD / "first_steps_seed1.json").read_text())
    assert any("waypoints" in row for row in recorded), "the trace must hold diffusion steps"
    replayed = trace_first_steps(HERD / "checkpoints" / "best", steps=len(recorded))
    assert trace_mismatches(replayed, recorded) == []

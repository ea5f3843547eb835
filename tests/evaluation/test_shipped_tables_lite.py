"""The HeRD checkpoint behind experiments/tables_lite still plays what the committed tables recorded.

Its whole episodes replay only on CPUs with the recording's float kernels (herd.evaluation.trace), so it is
held to a trace of its first steps in a large room. The SAM checkpoints replay whole episodes:
test_shipped_sam_replays.py.
"""

import json
from pathlib import Path

from herd.evaluation.trace import trace_first_steps, trace_mismatches

RUNS = Path(__file__).resolve().parents[2] / "experiments" / "tables_lite" / "runs"


def test_the_shipped_herd_checkpoint_replays_its_first_recorded_steps():
    run = RUNS / "herd_seed0"
    recorded = json.loads((run / "first_steps_large_columns_seed1.json").read_text())
    assert any("waypoints" in row for row in recorded), "the trace must hold diffusion steps"
    replayed = trace_first_steps(run / "checkpoints" / "best", steps=len(recorded), layout="large_columns")
    assert trace_mismatches(replayed, recorded) == []

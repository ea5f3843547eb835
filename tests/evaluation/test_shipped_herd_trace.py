"""The lite-60k HeRD checkpoint behind the README's results table still plays its recorded first steps.

Its whole episodes replay only on CPUs with the recording's float kernels (herd.evaluation.trace), so it is
held to a trace of its first steps in a large room, diffusion steps among them. The trace was recorded with
`python -m herd.evaluation.trace RUN/checkpoints/best --steps 12 --layout large_columns --out
RUN/first_steps_large_columns_seed1.json`. The SAM checkpoints replay whole episodes:
test_shipped_sam_replays.py.
"""

import json
from pathlib import Path

from herd.evaluation.trace import trace_first_steps, trace_mismatches

RUN = Path(__file__).resolve().parents[2] / "experiments" / "tables_60k" / "runs" / "herd_seed0"


def test_the_shipped_herd_checkpoint_replays_its_first_recorded_steps(monkeypatch):
    monkeypatch.chdir(RUN.parents[3])  # its config names the diffusion checkpoint from the repository root
    recorded = json.loads((RUN / "first_steps_large_columns_seed1.json").read_text())
    assert any("waypoints" in row for row in recorded), "the trace must hold diffusion steps"
    replayed = trace_first_steps(RUN / "checkpoints" / "best", steps=len(recorded), layout="large_columns")
    assert trace_mismatches(replayed, recorded) == []

"""The analyses committed beside the lite-60k tables (and the sampler and training-room comparisons) are what
their scripts print from the committed CSVs now: a run shipped without regenerating them, or a script
changed without its output, fails here."""

import subprocess
import sys
from pathlib import Path

import pytest

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


@pytest.mark.parametrize(
    "script, output",
    [
        ("tables_60k/seeds.py", "tables_60k/seeds.md"),
        ("tables_60k/distance.py", "tables_60k/distance.md"),
        ("tables_60k/cross_eval.py", "tables_60k/cross_eval.md"),
        ("herd_sampler/compare.py", "herd_sampler/results.md"),
        ("training_room_60k/compare.py", "training_room_60k/results.md"),
    ],
)
def test_a_committed_analysis_regenerates_byte_for_byte(script, output):
    printed = subprocess.run(
        [sys.executable, str(EXPERIMENTS / script)], check=True, capture_output=True, text=True
    ).stdout
    assert printed == (EXPERIMENTS / output).read_text(), f"regenerate: python experiments/{script} > {output}"

"""The lite-60k analyses committed beside the tables are what their scripts print from the tables' CSVs now:
a run shipped without regenerating them, or a script changed without its output, fails here."""

import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parents[2] / "experiments" / "tables_60k"


@pytest.mark.parametrize("script", ["seeds", "distance", "cross_eval"])
def test_a_committed_analysis_regenerates_byte_for_byte(script):
    printed = subprocess.run(
        [sys.executable, str(HERE / f"{script}.py")], check=True, capture_output=True, text=True
    ).stdout
    assert printed == (HERE / f"{script}.md").read_text(), f"regenerate: python {HERE.name}/{script}.py > {script}.md"

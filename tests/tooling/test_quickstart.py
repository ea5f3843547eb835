"""`make run`'s pipeline at a tiny scale: all six stages, then a second invocation that redoes nothing."""

import subprocess
import sys

CMD = [sys.executable, "-m", "herd.quickstart", "--scale", "0.01", "--episodes", "1", "--no-progress"]


def test_the_quickstart_runs_every_stage_and_a_rerun_skips_them(tmp_path):
    out = tmp_path / "qs"
    first = subprocess.run([*CMD, "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert first.returncode == 0, first.stdout + first.stderr
    for stage in ("[1/6]", "[2/6]", "[3/6]", "[4/6]", "[5/6]"):
        assert stage in first.stdout
    table = (out / "results" / "table1.md").read_text()
    assert "| SAM (baseline) | SmallEmpty |" in table and "| HeRD | SmallEmpty |" in table
    assert (out / "results" / "curves.png").is_file()
    assert len(list(out.glob("*/eval/*/videos/*.gif"))) == 2  # one per policy
    herd_config = (out / "herd" / "checkpoints").glob("step_*/config.json")
    assert any('"type": "herd"' in p.read_text() for p in herd_config)

    again = subprocess.run([*CMD, "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stdout + again.stderr
    assert again.stdout.count("resuming from") == 3  # sam, diffusion and herd find their finished runs
    assert "done before" in again.stdout and again.stdout.count("kept from") == 2
    assert (out / "results" / "table1.md").read_text() == table

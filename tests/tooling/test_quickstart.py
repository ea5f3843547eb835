"""`make run`'s pipeline: the quick rows, the shipped rows and the paper's numbers in one table.

The real pipeline at a tiny scale (all six stages, then a second invocation that redoes nothing) is a slow
test; the default suite runs the same evaluation and table with the training stages replaced by copies
of the shipped checkpoints, so that the quick and the shipped rows are one checkpoint on the same rooms.
"""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from herd import quickstart
from herd.evaluation import shipped

CMD = [sys.executable, "-m", "herd.quickstart", "--scale", "0.01", "--episodes", "1", "--no-progress"]
SHIPPED_ROWS = ("| SAM (shipped, lite-60k) | SmallEmpty |", "| HeRD (shipped, lite-60k, trained in large rooms) |")


@pytest.mark.slow
def test_the_quickstart_runs_every_stage_and_a_rerun_skips_them(tmp_path):
    out = tmp_path / "qs"
    first = subprocess.run([*CMD, "--out", str(out)], capture_output=True, text=True, timeout=900)
    assert first.returncode == 0, first.stdout + first.stderr
    for stage in ("[1/6]", "[2/6]", "[3/6]", "[4/6]", "[5/6]", "[6/6]"):
        assert stage in first.stdout
    table = (out / "results" / "table1.md").read_text()
    assert "| SAM (quick, 15 steps: 5 warm-up + 10 learning) | SmallEmpty |" in table
    assert "| HeRD (quick, from SAM, 5 steps: 1 warm-up + 4 fine-tuning) |" in table
    assert all(row in table for row in SHIPPED_ROWS) and all(row in first.stdout for row in SHIPPED_ROWS)
    assert "curves.png not written" in first.stdout  # 15 SAM steps end no training episode: nothing to draw
    assert len(list(out.glob("*/eval/*/videos/*.gif"))) == 2  # one per quick policy
    assert len(list(out.glob("shipped/*/eval/*/videos/*.gif"))) == 2  # one per shipped policy
    assert 0 < (out / "results" / "shipped_sam_vs_herd.gif").stat().st_size < 1_000_000
    herd_config = (out / "herd" / "checkpoints").glob("step_*/config.json")
    assert any('"type": "herd"' in p.read_text() for p in herd_config)
    assert "python -m herd.train +experiment=herd" in first.stdout  # the next commands

    again = subprocess.run([*CMD, "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stdout + again.stderr
    assert again.stdout.count("resuming from") == 3  # sam, diffusion and herd find their finished runs
    assert "done before" in again.stdout and again.stdout.count("kept from") == 4
    assert (out / "results" / "table1.md").read_text() == table


def fake_training(source):
    """A train_stage that 'trains' sam and herd by copying the shipped checkpoint in as their last step."""

    def train_stage(name, overrides, run_dir, progress):
        if name in ("sam", "herd") and not (run_dir / "checkpoints").is_dir():  # a second run finds it trained
            step = run_dir / "checkpoints" / "step_00000001"
            shutil.copytree(shipped.checkpoint_folder(source[name]), step)
            (run_dir / "checkpoints" / "last").write_text(step.name)
        return {"finished": True}

    return train_stage


def test_one_table_holds_quick_shipped_and_paper_rows_on_the_same_rooms(
    tmp_path, monkeypatch, capsys, one_torch_thread
):
    source = shipped.copy_shipped(tmp_path / "source")  # configs already pointing at each other's copies
    monkeypatch.setattr(quickstart, "train_stage", fake_training(source))
    monkeypatch.setattr(quickstart, "collect_stage", lambda out, s, progress: None)
    out = tmp_path / "qs"
    result = quickstart.run(out, quickstart.Schedule(episodes=1), progress=False)
    printed = capsys.readouterr().out
    written = (out / "results" / "table1.md").read_text()
    # each stage line says the number its row (and its progress bar's total, warm-up included) says
    assert "[1/6] train the high level: SAM on small_empty, 1,500 steps: 500 warm-up + 1,000 learning ->" in printed
    assert "diffusion low level, 500 steps: 100 warm-up + 400 fine-tuning ->" in printed
    for text in (printed, written):
        assert "| SAM (quick, 1,500 steps: 500 warm-up + 1,000 learning) | SmallEmpty |" in text
        assert "| HeRD (quick, from SAM, 500 steps: 100 warm-up + 400 fine-tuning) |" in text
        assert all(row in text for row in SHIPPED_ROWS)
        assert "| paper boxes |" in text and "| 9.90 ± 0.30 |" in text and "| 115 ± 23 |" in text  # the paper's
    assert "Shipped rows: the repository's committed checkpoints" in written
    rows = {r["method"]: r for r in result["rows"]}
    assert len(rows) == 4
    for name in ("SAM", "HeRD"):  # one checkpoint as quick and as shipped row: the same rooms, the same episodes
        quick, ship = (rows[m] for m in sorted(rows) if m.startswith(f"{name} ("))  # (quick ...) < (shipped ...)
        assert (quick["boxes_mean"], quick["distance_mean"]) == (ship["boxes_mean"], ship["distance_mean"])
    assert (out / "shipped" / "herd" / "checkpoints" / "best" / "state.pt").is_file()
    assert 0 < (out / "results" / "shipped_sam_vs_herd.gif").stat().st_size < 1_000_000
    assert f"python -m herd.evaluate {out}/shipped/herd/checkpoints/best" in printed

    quickstart.run(out, quickstart.Schedule(episodes=1), progress=False, with_shipped=False)
    printed = capsys.readouterr().out
    assert "kept from" in printed and "evaluating on" not in printed  # the quick evaluations are reused
    assert "(shipped" not in (out / "results" / "table1.md").read_text()
    assert (
        "| SAM (quick, 1,500 steps: 500 warm-up + 1,000 learning) |" in printed
        and "(shipped" not in printed.split("### Table I")[1]
    )


def test_the_schedules_and_their_labels():
    s = quickstart.Schedule()
    texts = quickstart.stage_texts(s)
    assert texts == {
        "sam": "1,500 steps: 500 warm-up + 1,000 learning",
        "diffusion": "300 steps",
        "herd": "500 steps: 100 warm-up + 400 fine-tuning",
    }
    for name, overrides in quickstart.stage_overrides(Path("qs"), s).items():  # the bar's total is the same
        value = {o.split("=")[0]: o.split("=", 1)[1] for o in overrides}
        bar_total = int(value["trainer.total_steps"]) + int(value.get("trainer.learning_starts", 0))
        assert texts[name].startswith(f"{bar_total:,} steps"), name
    assert quickstart.SCHEDULES["fast"] == quickstart.Schedule()
    assert quickstart.Schedule().scaled(0.01).episodes == quickstart.Schedule().episodes
    issue11 = quickstart.SCHEDULES["issue11"]
    assert (issue11.sam_steps, issue11.diffusion_steps, issue11.herd_steps, issue11.episodes) == (5000, 1000, 1500, 10)

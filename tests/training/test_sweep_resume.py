"""A joblib multirun started twice: each job finds its own run folder again and resumes from it.

What a resubmitted sweep relies on: run folders are a function of the overrides alone (no time stamp,
no job number), the resume-free keys are left out of them, and each job reads its own checkpoint.
The first sweep stops every job at its first episode end (run.max_wall_minutes, a resume-free
key), so the second one has training left to do.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

from herd.training.checkpoint import load_checkpoint, resolve_checkpoint

SEEDS = (0, 1)
# the overrides that name a run (task overrides outside conf/config.yaml's exclude_keys), seed aside
NAMED = (
    "+experiment=sam",
    "env=small_empty",
    "env.inactivity_cutoff=4",
    "trainer.total_steps=10",
    "trainer.learning_starts=5",
    "trainer.batch_size=2",
    "trainer.buffer_size=16",
    "run.log_every=1",
)
UNNAMED = ("eval.episodes=0", "logger=csv", "run.progress_bar=false", "run.threads=1")  # 2 jobs, 2 cores
LAUNCHER = ("hydra/launcher=joblib", "hydra.launcher.n_jobs=2")
ENV = {**os.environ, "RL_LOGGING_LEVEL": "WARNING", "WANDB_MODE": "disabled"}


def _sweep(sweep_dir: Path, *extra: str) -> list[dict]:
    """Run the multirun; returns the result each job printed, in the order printed.

    The jobs share one stdout, and a line may reach it in two writes (text, then newline), so results
    are decoded where they start rather than line by line.
    """
    seeds = ",".join(map(str, SEEDS))
    cmd = [sys.executable, "-m", "herd.train", "-m", *NAMED, f"seed={seeds}", *UNNAMED, *LAUNCHER, *extra]
    cmd.append(f"hydra.sweep.dir={sweep_dir}")
    out = subprocess.run(cmd, capture_output=True, text=True, env=ENV, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    decoder, text = json.JSONDecoder(), out.stdout
    results = [decoder.raw_decode(text, at)[0] for at in _starts(text, '{"frames"')]
    assert len(results) == len(SEEDS), out.stdout
    for result in results:  # each job said where it resumed from, if it did
        said = f"resuming from {result['resumed_from']} (step" in out.stdout
        assert said == (result["resumed_from"] is not None), out.stdout
    return results


def _starts(text: str, word: str) -> list[int]:
    at, found = text.find(word), []
    while at >= 0:
        found.append(at)
        at = text.find(word, at + 1)
    return found


def _logged_steps(run_dir: Path) -> list[int]:
    """The steps of the CSV scalar logged at every step, in the order written (a resumed run appends)."""
    (path,) = (run_dir / "logs").rglob("scalars/train/buffer_size.csv")
    return [int(line.split(",")[0]) for line in path.read_text().split()]


def _folders(sweep_dir: Path) -> set[str]:
    return {p.name for p in (sweep_dir / "sam").iterdir() if not p.is_symlink()}  # `latest` is a link


def test_a_joblib_multirun_started_again_resumes_every_job_from_its_own_folder(tmp_path):
    expected = {",".join(sorted((*NAMED, f"seed={seed}"))) for seed in SEEDS}  # Hydra's override_dirname

    first = _sweep(tmp_path, "run.max_wall_minutes=1e-9")
    assert _folders(tmp_path) == expected
    stopped = {Path(r["run_dir"]).name: r for r in first}
    assert set(stopped) == expected
    assert all(not r["finished"] and r["resumed_from"] is None and r["frames"] < 15 for r in first)

    second = _sweep(tmp_path)
    assert _folders(tmp_path) == expected  # the same folders: found again, none added
    assert (tmp_path / "sam" / "latest").resolve().name in expected  # the job that started last
    for result in second:
        run_dir = Path(result["run_dir"])
        own = stopped[run_dir.name]
        assert result["resumed_from"] == str(run_dir / "checkpoints" / f"step_{own['frames']:08d}")
        assert result["finished"] and result["frames"] == 15 and result["updates"] == 10
        state, config = load_checkpoint(resolve_checkpoint(run_dir))
        assert state["counters"]["frames"] == 15 and f"seed={config['seed']}" in run_dir.name.split(",")
        assert _logged_steps(run_dir) == list(range(1, 16))  # steps 1..X, then X+1..15 appended: not from 1 again

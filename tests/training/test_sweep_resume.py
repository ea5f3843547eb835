"""A joblib multirun uses the single command's run folders: its jobs resume single runs and vice versa.

What a resubmitted sweep relies on: run folders are a function of the overrides alone (no time stamp,
no job number, no sweep folder: conf/config.yaml's hydra.sweep.dir/subdir resolve per job to
hydra.run.dir), the resume-free keys are left out of them, and each job reads its own checkpoint.
The commands run in a temporary working folder, so `runs/` is made there as a user's would be.
The first sweep stops every job at its first episode end (run.max_wall_minutes, a resume-free
key); the single command for seed 0 then finishes that job's run, and the second sweep resumes seed 1
and finds seed 0 finished.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

from herd.io.checkpoint import load_checkpoint, resolve_checkpoint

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
    "trainer.lr=1e-2",  # a multirun job spells it 0.01: the folder must still be the single command's
)
UNNAMED = ("eval.episodes=0", "logger=csv", "run.progress_bar=false", "run.threads=1")  # 2 jobs, 2 cores
LAUNCHER = ("hydra/launcher=joblib", "hydra.launcher.n_jobs=2")
ENV = {**os.environ, "RL_LOGGING_LEVEL": "WARNING", "WANDB_MODE": "disabled"}


def _train(cwd: Path, *args: str, jobs: int) -> list[dict]:
    """Run herd.train in `cwd`; returns the result each job printed, in the order printed.

    The jobs of a multirun share one stdout, and a line may reach it in two writes (text, then newline),
    so results are decoded where they start rather than line by line.
    """
    cmd = [sys.executable, "-m", "herd.train", *args, *UNNAMED]
    out = subprocess.run(cmd, capture_output=True, text=True, env=ENV, cwd=cwd, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    decoder, text = json.JSONDecoder(), out.stdout
    results = [decoder.raw_decode(text, at)[0] for at in _starts(text, '{"frames"')]
    assert len(results) == jobs, out.stdout
    for result in results:  # each job said where it resumed from, if it did
        said = f"resuming from {result['resumed_from']} (step" in out.stdout
        assert said == (result["resumed_from"] is not None), out.stdout
    return results


def _sweep(cwd: Path, *extra: str) -> dict[int, dict]:
    """The multirun over SEEDS: each job's result by its seed."""
    seeds = ",".join(map(str, SEEDS))
    results = _train(cwd, "-m", *NAMED, f"seed={seeds}", *LAUNCHER, *extra, jobs=len(SEEDS))
    return {_seed(Path(r["run_dir"])): r for r in results}


def _seed(run_dir: Path) -> int:
    (seed,) = (int(item.removeprefix("seed-")) for item in run_dir.name.split("__") if item.startswith("seed-"))
    return seed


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


def _folders(runs: Path) -> set[str]:
    return {p.name for p in (runs / "sam").iterdir() if not p.is_symlink()}  # `latest` is a link


def test_a_joblib_multirun_shares_the_single_commands_run_folders_and_resumes_them(tmp_path):
    runs = tmp_path / "runs"
    # the folder the single command names: runs/<name>/<its overrides, canonical and sorted>
    from herd.io.run_names import run_name  # the single command's name (canonical: 1e-2 is 0.01)
    from herd.training.run_folder import name_free_keys

    folder = {seed: runs / "sam" / run_name([*NAMED, f"seed={seed}", *UNNAMED], name_free_keys()) for seed in SEEDS}
    expected = {path.name for path in folder.values()}

    first = _sweep(tmp_path, "run.max_wall_minutes=1e-9")
    assert set(first) == set(SEEDS) and _folders(runs) == expected
    assert {p.name for p in runs.iterdir()} == {"sam", "multirun.yaml"}  # no runs/multirun/, no runs/default/
    for seed, result in first.items():
        assert result["run_dir"] == str(folder[seed])
        assert not result["finished"] and result["resumed_from"] is None and result["frames"] < 15

    # the single command with seed 0's overrides finds that job's folder and finishes its run
    (single,) = _train(tmp_path, *NAMED, "seed=0", jobs=1)
    assert single["run_dir"] == str(folder[0])
    assert single["resumed_from"] == str(folder[0] / "checkpoints" / f"step_{first[0]['frames']:08d}")
    assert single["finished"] and single["frames"] == 15 and single["updates"] == 10

    second = _sweep(tmp_path)
    assert _folders(runs) == expected  # the same folders: found again, none added
    assert (runs / "sam" / "latest").resolve().name in expected  # the job that started last
    assert second[0]["resumed_from"] == str(folder[0] / "checkpoints" / "step_00000015")  # the single run's
    assert second[1]["resumed_from"] == str(folder[1] / "checkpoints" / f"step_{first[1]['frames']:08d}")
    for seed, result in second.items():
        run_dir = folder[seed]
        assert result["run_dir"] == str(run_dir)
        assert result["finished"] and result["frames"] == 15 and result["updates"] == 10
        state, config = load_checkpoint(resolve_checkpoint(run_dir))
        assert state["counters"]["frames"] == 15 and config["seed"] == seed
        assert _logged_steps(run_dir) == list(range(1, 16))  # steps 1..X, then X+1..15 appended: not from 1 again

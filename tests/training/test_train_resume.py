"""End to end: train a few hundred steps, kill, resume, evaluate; the resumed run equals an uninterrupted one."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from herd.training.checkpoint import load_checkpoint, resolve_checkpoint

TINY = [
    "+experiment=sam",
    "env=small_empty",
    "trainer.total_steps=100",
    "trainer.learning_starts=16",
    "trainer.batch_size=4",
    "trainer.buffer_size=64",
    "trainer.checkpoint_every=24",
    "trainer.log_every=20",
    "env.inactivity_cutoff=6",
    "eval.episodes=1",
    "eval.videos=0",
    "logger=csv",
    "trainer.progress_bar=false",
]
ENV = {**os.environ, "RL_LOGGING_LEVEL": "WARNING", "WANDB_MODE": "disabled"}


def _train(run_dir: Path, extra: tuple[str, ...] = ()) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "herd.train", *TINY, *extra, f"hydra.run.dir={run_dir}"]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=ENV)


def _final_weights(run_dir: Path) -> dict[str, torch.Tensor]:
    state, _ = load_checkpoint(resolve_checkpoint(run_dir))
    assert state["counters"]["frames"] == 116
    return state["qnet"]


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> Path:
    run_dir = tmp_path_factory.mktemp("full")
    proc = _train(run_dir)
    out, _ = proc.communicate(timeout=300)
    assert proc.returncode == 0, out
    return run_dir


def test_killed_and_resumed_run_ends_with_the_same_weights(uninterrupted, tmp_path):
    run_dir = tmp_path / "killed"
    proc = _train(run_dir)
    pointer = run_dir / "checkpoints" / "last"
    deadline = time.time() + 300
    while not pointer.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL, "the run finished before it could be killed"
    killed_at = load_checkpoint(resolve_checkpoint(run_dir))[0]["counters"]["frames"]
    assert killed_at < 116

    again = _train(run_dir)
    out, _ = again.communicate(timeout=300)
    assert again.returncode == 0, out
    assert "resuming from" in out
    result = json.loads(next(line for line in out.splitlines() if line.startswith('{"frames"')))
    assert result["finished"] and result["resumed_from"]
    want, got = _final_weights(uninterrupted), _final_weights(run_dir)
    assert want.keys() == got.keys()
    for key in want:
        assert torch.equal(want[key], got[key]), key


def test_run_folder_has_logs_eval_and_a_self_describing_checkpoint(uninterrupted):
    folder = resolve_checkpoint(uninterrupted)
    state, config = load_checkpoint(folder)
    assert config["qnet"]["name"] == "lite" and config["trainer"]["total_steps"] == 100
    assert (folder / "buffer").is_dir() and not (folder / "buffer" / "prefetch.pkl").exists()
    assert set(state) >= {"qnet", "loss", "optimizer", "updater", "egreedy", "counters", "rng"}
    assert list((uninterrupted / "logs").rglob("*.csv")), "no CSV metrics written"
    assert list((uninterrupted / "logs").rglob("eval/dqn/small_empty/boxes_mean.csv")), "no eval/ metrics logged"
    summary = json.loads((uninterrupted / "eval" / "summary.json").read_text())
    assert summary["dqn"]["small_empty"]["episodes"] == 1


def test_evaluate_compares_with_random_on_shared_seeds(uninterrupted, tmp_path):
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "herd.evaluate",
            str(uninterrupted),
            "--episodes",
            "2",
            "--baseline",
            "random",
            "--videos",
            "1",
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        env=ENV,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    assert "| dqn | small_empty |" in out.stdout and "| random | small_empty |" in out.stdout
    rows = (tmp_path / "episodes.csv").read_text().splitlines()
    assert len(rows) == 1 + 4
    assert sorted(p.name for p in (tmp_path / "videos").iterdir()) == [
        "dqn_small_empty_ep00.gif",
        "random_small_empty_ep00.gif",
    ]


def test_another_config_is_refused_with_a_clear_error(uninterrupted):
    proc = _train(uninterrupted, ("trainer.lr=0.5",))
    out, _ = proc.communicate(timeout=300)
    assert proc.returncode != 0
    assert "written by another config" in out and "trainer.lr" in out


MINI = ["trainer.batch_size=2", "trainer.buffer_size=16", "logger=none", "trainer.progress_bar=false"]


def _train_to_end(*overrides: str) -> None:
    """A tiny training run in a subprocess that must succeed."""
    cmd = [sys.executable, "-m", "herd.train", *overrides, *MINI]
    out = subprocess.run(cmd, capture_output=True, text=True, env=ENV, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr


def test_a_joblib_multirun_writes_one_resumable_folder_per_job(tmp_path):
    _train_to_end(
        "-m",
        *TINY[:2],
        "seed=0,1",
        "trainer.total_steps=10",
        "trainer.learning_starts=5",
        "eval.episodes=0",
        "env.inactivity_cutoff=4",
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
        f"hydra.sweep.dir={tmp_path}",
    )
    folders = sorted(p.parent.parent.name for p in tmp_path.glob("sam/*/checkpoints/last"))
    assert len(folders) == 2 and "seed=0" in folders[0] and "seed=1" in folders[1]


def test_herd_experiment_trains_on_mixed_rooms_and_evaluates_the_four_layouts(tmp_path):
    _train_to_end(
        "+experiment=herd",
        "trainer.total_steps=12",
        "trainer.learning_starts=6",
        "eval.episodes=1",
        "eval.videos=0",
        "env.inactivity_cutoff=3",
        f"hydra.run.dir={tmp_path}",
    )
    summary = json.loads((tmp_path / "eval" / "summary.json").read_text())
    assert sorted(summary["dqn"]) == ["large_columns", "large_divider", "small_columns", "small_empty"]
    _, config = load_checkpoint(resolve_checkpoint(tmp_path))
    assert config["env"]["layout"] == "large_mixed" and config["reward"]["progress"] == "max"

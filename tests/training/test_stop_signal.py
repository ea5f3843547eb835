"""Ctrl-C or SIGTERM during training: one line, no traceback, a checkpoint at the step named, resumable.

A real `python -m herd.train` in its own process group; Ctrl-C is sent to the whole group as a terminal
does (so the overlapped collector's learner process gets it too), SIGTERM to the trainer alone as `kill`.
"""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from herd.io.checkpoint import load_checkpoint, resolve_checkpoint

RUN = [
    "+experiment=sam",
    "env=small_empty",
    "trainer.total_steps=100",
    "trainer.learning_starts=16",
    "trainer.batch_size=4",
    "trainer.buffer_size=64",
    "qnet.kwargs.widths=[8,8,8]",
    "qnet.kwargs.blocks=[0,0,0]",
    "env.inactivity_cutoff=6",
    "run.threads=1",
    "run.log_every=4",
    "run.eval_every=0",
    "run.progress_bar=false",
    "eval.episodes=0",
    "logger=csv",
]
ENV = {**os.environ, "RL_LOGGING_LEVEL": "WARNING", "WANDB_MODE": "disabled"}
STOPPED = re.compile(r"^stopped at step (\d+); the same command resumes$")


def _train(run_dir: Path, collector: str) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "herd.train", *RUN, f"run.collector={collector}", f"hydra.run.dir={run_dir}"]
    return subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=ENV, start_new_session=True
    )


def _logged_steps(run_dir: Path) -> int:
    """The newest step the run has logged (0 before its first log)."""
    found = list((run_dir / "logs").rglob("scalars/train/buffer_size.csv"))
    rows = found[0].read_text().split() if found else []
    return int(rows[-1].split(",")[0]) if rows else 0


@pytest.mark.parametrize(
    ("collector", "signum", "exit_code"),
    [("sync", signal.SIGINT, 130), ("overlap", signal.SIGINT, 130), ("overlap", signal.SIGTERM, 143)],
)
def test_a_signal_stops_with_one_line_and_a_checkpoint_the_same_command_resumes(collector, signum, exit_code, tmp_path):
    proc = _train(tmp_path, collector)
    deadline = time.time() + 240
    while _logged_steps(tmp_path) < 28 and proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)  # past the warm-up: the overlapped run's learner process is running
    assert proc.poll() is None, "the run ended before it could be stopped"
    if signum == signal.SIGINT:
        os.killpg(proc.pid, signum)  # a terminal's Ctrl-C reaches the whole process group
    else:
        proc.send_signal(signum)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == exit_code, out
    assert "Traceback" not in out and "KeyboardInterrupt" not in out and "leaked" not in out, out
    stopped = [m for m in map(STOPPED.match, out.splitlines()) if m]
    assert len(stopped) == 1, out
    step = int(stopped[0].group(1))
    assert 28 <= step < 116
    state, _ = load_checkpoint(resolve_checkpoint(tmp_path))
    assert state["counters"]["frames"] == step
    if signum == signal.SIGTERM:  # resuming is the SIGINT cases' to show (the suite runs on two cores)
        return

    again = _train(tmp_path, collector)
    out, _ = again.communicate(timeout=300)
    assert again.returncode == 0, out
    assert f"(step {step})" in next(line for line in out.splitlines() if line.startswith("resuming from"))
    result = json.loads(next(line for line in out.splitlines() if line.startswith('{"frames"')))
    assert result["finished"] and result["frames"] == 116

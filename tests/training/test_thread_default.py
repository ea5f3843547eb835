"""The default torch thread count cannot stall a run on shared cores: `auto`, one thread per process,
unless run.threads / --threads says otherwise (0: torch's default, asked for by name), applied by every
entry point through herd.io.threads and said in one line at start."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf

from herd.io.threads import AUTO, add_threads_option, set_threads, thread_count, threads_line
from herd.training.settings import RunSettings, check_section

CONF = str(Path(__file__).resolve().parents[2] / "conf")

AUTO_LINE = "torch threads: 1 (run.threads=auto: one per process on CPU; set run.threads=N)"


@pytest.fixture
def two_threads():
    """torch at two threads (its default on the 2-core machine) for the test, then as before."""
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    yield
    torch.set_num_threads(before)


def compose_config(*overrides: str):
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(version_base="1.3", config_dir=CONF):
        return compose("config", overrides=list(overrides))


def test_the_configs_default_is_auto_one_thread_per_process():
    assert compose_config("+experiment=sam").run.threads == AUTO
    assert thread_count(AUTO) == 1 and thread_count(0) == 0 and thread_count(3) == 3 and thread_count("2") == 2
    for bad in (-1, "many", True, 1.5):
        with pytest.raises(ValueError, match="threads must be >= 0 or auto"):
            thread_count(bad)


def _run_section(*overrides: str) -> dict:
    return OmegaConf.to_container(compose_config("+experiment=sam", *overrides).run, resolve=True)


def test_the_config_check_takes_auto_and_counts_and_names_a_bad_value():
    assert check_section(RunSettings, _run_section("run.threads=auto"), "run") == []
    assert check_section(RunSettings, _run_section("run.threads=0"), "run") == []
    (problem,) = check_section(RunSettings, _run_section("run.threads=many"), "run")
    assert problem.startswith("run.threads must be >= 0 or auto") and problem.endswith("got 'many'")


def test_a_default_training_run_pins_one_thread_and_says_so(tiny_config, two_threads, tmp_path, capsys):
    """The synchronous loop of a short run: torch's two threads before, one now."""
    from herd.training.dqn_trainer import DQNTrainer

    trainer = DQNTrainer(tiny_config("trainer.total_steps=8", "trainer.learning_starts=4"), tmp_path)
    trainer.close()
    assert trainer.collector == "sync" and torch.get_num_threads() == 1
    assert AUTO_LINE in capsys.readouterr().out.splitlines()


def test_explicit_counts_are_kept_and_zero_is_torchs_default(two_threads, capsys):
    assert set_threads(0, "run.threads") == 2  # torch's default left as it is
    assert set_threads(0, "run.threads", per_process=True) == 1  # the overlapped collector: one each
    assert set_threads(2) == 2
    assert capsys.readouterr().out.splitlines() == [
        "torch threads: 2 (run.threads=0: torch's default, one per core)",
        "torch threads: 1 (run.threads=0 with one process per core: one each)",
    ]
    line = threads_line("auto", "--threads", 1)
    assert line == "torch threads: 1 (--threads auto: one per process on CPU; set --threads N)"


def test_the_threads_option_defaults_to_auto_and_rejects_bad_values(capsys):
    parser = argparse.ArgumentParser()
    add_threads_option(parser)
    assert parser.parse_args([]).threads == AUTO
    assert parser.parse_args(["--threads", "3"]).threads == 3
    assert parser.parse_args(["--threads", "auto"]).threads == AUTO
    with pytest.raises(SystemExit):
        parser.parse_args(["--threads", "-1"])
    assert "--threads must be >= 0 or auto" in capsys.readouterr().err


def test_herd_evaluate_pins_one_thread_by_default(two_threads, tmp_path, capsys):
    from herd.evaluate import main

    with pytest.raises(SystemExit):
        main([str(tmp_path / "no_such_run")])
    assert torch.get_num_threads() == 1
    assert "torch threads: 1 (--threads auto: one per process on CPU; set --threads N)" in capsys.readouterr().out


def test_herd_collect_pins_one_thread_by_default(tmp_path):
    """The command itself (a subprocess that starts at torch's default): the line comes before its error."""
    env = {**os.environ, "OMP_NUM_THREADS": "2", "RL_LOGGING_LEVEL": "WARNING"}
    cmd = [sys.executable, "-m", "herd.collect", f"out={tmp_path / 'demos'}", "episodes=0", "progress_bar=false"]
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300)
    assert out.returncode == 1 and "episodes must be at least 1" in out.stderr
    assert "torch threads: 1 (threads=auto: one per process on CPU; set threads=N)" in out.stdout.splitlines()
    assert not Path(tmp_path / "demos").exists()

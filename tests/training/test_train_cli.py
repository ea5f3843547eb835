"""herd.train's front door: a typo'd key named with the right fix, nothing left behind by a start that fails
on its config, a --help page of its own, and the console commands beside `python -m`."""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from herd.io.override_typos import closest_keys, unknown_keys
from herd.train import discard_unused_run_folder

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "RL_LOGGING_LEVEL": "WARNING", "WANDB_MODE": "disabled", "OMP_NUM_THREADS": "1"}


def _run(cwd: Path, module: str, *args: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", module, *args]
    return subprocess.run(cmd, capture_output=True, text=True, env=ENV, cwd=cwd, timeout=300)


def test_a_typo_without_plus_names_the_closest_key_not_a_plus(tmp_path):
    out = _run(tmp_path, "herd.train", "+experiment=sam", "trainer.totl_steps=5")
    assert out.returncode != 0 and "Traceback" not in out.stderr
    assert out.stderr.strip() == (
        "python -m herd.train: error: trainer.totl_steps is not a config key; did you mean trainer.total_steps?"
    )
    assert "+trainer.totl_steps" not in out.stderr + out.stdout  # Hydra's fix would add a key nothing reads
    assert not (tmp_path / "runs").exists()


def test_herd_collect_names_its_closest_key_too(tmp_path):
    out = _run(tmp_path, "herd.collect", "episods=2", f"out={tmp_path / 'demos'}")
    assert out.returncode != 0 and "Traceback" not in out.stderr
    assert "episods is not a config key; did you mean episodes?" in out.stderr
    assert not (tmp_path / "demos").exists()


def test_every_unknown_key_is_named_and_valid_commands_pass():
    message = unknown_keys(["+experiment=herd", "trainer.lrr=5", "envv=small_empty", "seed=0,1"], "config")
    assert message == (
        "trainer.lrr is not a config key; did you mean trainer.lr?; envv is not a config key; did you mean env?"
    )
    assert (
        unknown_keys(["+experiment=sam", "trainer.total_steps=5", "seed=0,1", "hydra.job.chdir=false"], "config")
        is None
    )
    assert unknown_keys(["+trainer.new_key=1"], "config") is None  # an added key is the schema check's to judge
    assert unknown_keys(["env=smal_empty"], "config") is None  # Hydra lists the options itself
    assert "none is close; a new key is added with +trainer.zzz=3" in unknown_keys(["trainer.zzz=3"], "config")
    keys = ["trainer", "trainer.total_steps", "trainer.eps_steps", "seed"]
    assert closest_keys("trainer.totl_steps", keys) == ["trainer.total_steps"]
    assert closest_keys("trainr.total_steps", keys)[0] == "trainer.total_steps"


def test_a_start_that_fails_on_its_config_leaves_no_folder(tmp_path):
    (tmp_path / "runs" / "sam").mkdir(parents=True)
    (tmp_path / "runs" / "sam" / "other_run").mkdir()  # a folder beside it stays
    out = _run(tmp_path, "herd.train", "+experiment=sam", "trainer.init_qnet=runs/nowhere")
    assert out.returncode == 1 and "trainer.init_qnet=runs/nowhere: no checkpoint found" in out.stderr
    assert "Traceback" not in out.stderr
    assert sorted(p.name for p in (tmp_path / "runs" / "sam").iterdir()) == ["other_run"]  # no latest either
    (tmp_path / "runs" / "sam" / "other_run").rmdir()
    out = _run(tmp_path, "herd.train", "+experiment=sam", "trainer.batch_size=0")
    assert out.returncode == 1 and "trainer.batch_size" in out.stderr
    assert not (tmp_path / "runs").exists()  # the folders above it, empty now, went too


def test_only_a_folder_holding_nothing_but_hydras_files_is_removed(tmp_path):
    run = tmp_path / "runs" / "sam" / "experiment-sam"
    (run / ".hydra").mkdir(parents=True)
    (run / "train.log").write_text("")
    (run / "checkpoints").mkdir()  # an earlier start of the same run wrote this
    assert not discard_unused_run_folder(run, tmp_path) and run.is_dir()
    (run / "checkpoints").rmdir()
    assert discard_unused_run_folder(run, tmp_path) and not (tmp_path / "runs").exists()
    outside = tmp_path / "elsewhere" / "run"
    (outside / ".hydra").mkdir(parents=True)
    assert discard_unused_run_folder(outside, tmp_path / "cwd") and (tmp_path / "elsewhere").is_dir()


def test_help_lists_the_experiments_groups_launchers_and_examples_not_the_private_parts(tmp_path):
    out = _run(tmp_path, "herd.train", "--help")
    assert out.returncode == 0, out.stderr
    page = out.stdout
    for word in (
        "+experiment=NAME",
        "herd ",
        "sam ",
        "no_diffusion",
        "env ",
        "small_columns",
        "qnet ",
        "paper",
        "joblib",
        "slurm",
        "trainer.total_steps",
        "policy.checkpoints.diffusion",
        "examples:",
    ):
        assert word in page, word
    assert "_world" not in page and "_herd_base" not in page
    assert "== Config ==" not in page and len(page.splitlines()) < 60  # not Hydra's page with the whole config
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize("command", ["herd-train", "herd-evaluate", "herd-tables", "herd-collect"])
def test_console_commands_name_the_python_m_entry_points(command):
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    module, _, attr = scripts[command].partition(":")
    assert module == f"herd.{command.removeprefix('herd-')}"
    assert callable(getattr(importlib.import_module(module), attr))

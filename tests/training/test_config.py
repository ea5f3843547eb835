"""Every experiment and group composes, with the reference hyperparameters as defaults."""

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from herd.envs import LAYOUTS
from herd.training.builders import build_logger, close_logger, resolve_device

CONF = str(Path(__file__).resolve().parents[2] / "conf")


def _compose(*overrides: str):
    with initialize_config_dir(version_base="1.3", config_dir=CONF):
        return compose("config", overrides=list(overrides))


def test_defaults_are_the_reference_dqn_hyperparameters():
    t = _compose().trainer
    assert (t.batch_size, t.buffer_size, t.learning_starts, t.total_steps) == (32, 10000, 1000, 60000)
    assert (t.eps_init, t.eps_end, t.eps_steps, t.target_update_every) == (1.0, 0.01, 6000, 1000)
    assert (t.lr, t.momentum, t.weight_decay, t.grad_clip, t.gamma) == (0.01, 0.9, 1e-4, 10.0, 0.99)


def test_sam_experiment_uses_the_summed_progress_and_shortest_paths():
    cfg = _compose("+experiment=sam", "env=small_columns")
    assert cfg.name == "sam" and cfg.env.layout == "small_columns" and cfg.env.low_level == "spfa"
    assert cfg.reward.progress == "sum" and not cfg.reward.step_distance_penalty
    assert OmegaConf.to_container(cfg, resolve=True)["eval"]["layouts"] == ["small_columns"]


def test_herd_experiment_trains_on_mixed_rooms_with_the_herd_reward():
    cfg = _compose("+experiment=herd")
    assert cfg.name == "herd" and cfg.env.layout == "large_mixed"
    assert cfg.reward.progress == "max" and cfg.reward.step_distance_penalty and cfg.reward.step_distance_beta == 8
    assert list(cfg.eval.layouts) == ["small_empty", "small_columns", "large_columns", "large_divider"]


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("qnet", ["lite", "paper"])
def test_every_env_and_qnet_composes(layout, qnet):
    cfg = _compose(f"env={layout}", f"qnet={qnet}")
    assert cfg.env.layout == layout and cfg.qnet.name == qnet


@pytest.mark.parametrize("backend", ["csv", "tensorboard", "wandb", "none"])
def test_every_logger_composes_and_close_logger_closes_it(backend, tmp_path, monkeypatch):
    import wandb

    monkeypatch.setenv("WANDB_MODE", "disabled")
    cfg = _compose(f"logger={backend}")
    logger = build_logger(cfg, tmp_path)
    assert (logger is None) == (backend == "none")
    if logger is not None:
        logger.log_scalar("train/loss", 1.0, step=1)
    close_logger(logger)
    if backend == "csv":
        files = logger.experiment.files.values()
        assert files and all(f.closed for f in files)
    if backend == "tensorboard":
        assert logger.experiment.all_writers is None  # SummaryWriter.close() flushed and dropped its writers
    assert wandb.run is None  # a run left open is what the next wandb.init in this process would return


def test_wandb_logger_is_offline_with_the_configured_project_and_dir(tmp_path, monkeypatch):
    """Without WANDB_MODE (as outside .ci/run) the logger's own options must keep wandb offline."""
    import wandb

    monkeypatch.delenv("WANDB_MODE", raising=False)
    for var in ("WANDB_CONFIG_DIR", "WANDB_CACHE_DIR", "WANDB_DATA_DIR"):  # nothing written outside tmp_path
        monkeypatch.setenv(var, str(tmp_path / var.lower()))
    real_init, seen = wandb.init, []

    def offline_only_init(**kwargs):
        seen.append(kwargs)
        if kwargs.get("mode") != "offline":  # fail here rather than try to log in
            raise AssertionError(f"wandb.init would run online: {kwargs}")
        return real_init(**kwargs)

    monkeypatch.setattr(wandb, "init", offline_only_init)
    logger = build_logger(_compose("logger=wandb", "logger.project=herd-test"), tmp_path / "run")
    run = logger.experiment
    try:
        assert len(seen) == 1 and seen[0]["project"] == "herd-test" and seen[0]["dir"] == str(tmp_path / "run")
        assert run.offline and run.settings.mode == "offline" and run.project == "herd-test"
        assert Path(run.dir).is_relative_to(tmp_path / "run" / "wandb")
    finally:
        close_logger(logger)
    assert wandb.run is None


def test_a_resumed_run_logs_to_the_same_wandb_run_named_by_experiment_and_seed(tmp_path, monkeypatch):
    """The run id lives in the run folder, so building the logger again (a resume) reuses it; config logged."""
    import wandb

    monkeypatch.setenv("WANDB_MODE", "offline")
    for var in ("WANDB_CONFIG_DIR", "WANDB_CACHE_DIR", "WANDB_DATA_DIR"):
        monkeypatch.setenv(var, str(tmp_path / var.lower()))
    run_dir = tmp_path / "sam" / "env-small_columns__experiment-sam"
    cfg = _compose("+experiment=sam", "env=small_columns", "logger=wandb", "seed=3")
    ids, names, configs = [], [], []
    for _ in range(2):  # the first start, then a resume of the same folder
        logger = build_logger(cfg, run_dir)
        try:
            ids.append(logger.experiment.id)
            names.append(logger.experiment.name)
            configs.append(dict(logger.experiment.config))
        finally:
            close_logger(logger)
    assert ids[0] == ids[1] == (run_dir / "wandb_run_id").read_text().strip()
    assert names[0] == "sam/env-small_columns__experiment-sam__seed-3"
    assert configs[1]["trainer"]["batch_size"] == 32 and configs[1]["env"]["layout"] == "small_columns"
    assert wandb.run is None


def test_bad_device_is_a_clear_error():
    with pytest.raises(ValueError, match="device"):
        resolve_device("tpu")


def test_a_missing_gpu_is_one_line_before_any_link_is_made(tmp_path):
    """device=cuda without CUDA: the one-line error of every config problem, no traceback, no `latest`."""
    import os
    import subprocess
    import sys

    import torch

    if torch.cuda.is_available():
        pytest.skip("this machine has a GPU")
    run_dir = tmp_path / "sam" / "run"
    cmd = [sys.executable, "-m", "herd.train", "+experiment=sam", "device=cuda", f"hydra.run.dir={run_dir}"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=120, env={**os.environ, "WANDB_MODE": "disabled"})
    assert out.returncode != 0
    assert "device: device=cuda but no CUDA device is available" in out.stderr
    assert "Traceback" not in out.stderr and not (tmp_path / "sam" / "latest").exists()

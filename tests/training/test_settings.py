"""Typed config schemas: an unknown, mistyped, missing or out-of-range key is one clear error at start-up."""

import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf, open_dict

from herd.training.settings import ConfigError, check_config

ROOT = Path(__file__).resolve().parents[2]
CONF = str(ROOT / "conf")


def _compose(*overrides: str):
    with initialize_config_dir(version_base="1.3", config_dir=CONF):
        return compose("config", overrides=list(overrides))


@pytest.mark.parametrize("experiment", ["sam", "herd"])
def test_the_shipped_configs_pass(experiment):
    check_config(_compose(f"+experiment={experiment}"))


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["+trainer.lrr=0.1"], r"trainer\.lrr: unknown key \(did you mean trainer\.lr\?\)"),
        (["+run.max_wall_minute=5"], r"did you mean run\.max_wall_minutes\?"),
        (["trainer.lr=fast"], r"trainer\.lr: expected float, got 'fast'"),
        (["run.progress_bar=1"], r"run\.progress_bar: expected bool, got 1"),
        (["trainer.batch_size=2.5"], r"trainer\.batch_size: expected int, got 2\.5"),
        (["run.num_envs=0"], r"run\.num_envs must be positive, got 0"),
        (["trainer.learning_starts=-1"], r"trainer\.learning_starts must be >= 0"),
        (["trainer.name=ppo"], r"trainer\.name: unknown trainer 'ppo'; registered: diffusion, dqn"),
        (["+eval.episode=3"], r"eval\.episode: unknown key \(did you mean eval\.episodes\?\)"),
    ],
)
def test_a_bad_key_is_named(overrides, message):
    with pytest.raises(ConfigError, match=message):
        check_config(_compose(*overrides))


def test_every_problem_is_in_the_one_error():
    with pytest.raises(ConfigError) as err:
        check_config(_compose("+trainer.lrr=0.1", "run.threads=-1", "qnet.name=7"))
    text = str(err.value)
    assert "trainer.lrr" in text and "run.threads must be >= 0" in text and "qnet.name: expected str" in text


def test_a_missing_key_is_named():
    cfg = _compose()
    with open_dict(cfg):
        del cfg.run.log_every
    with pytest.raises(ConfigError, match=r"run\.log_every: missing"):
        check_config(cfg)


def test_herd_train_refuses_a_bad_config_in_one_line_before_the_run_starts(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "herd.train", "+trainer.lrr=0.1", f"hydra.run.dir={tmp_path / 'run'}"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 1
    assert result.stderr.strip().splitlines() == [
        "python -m herd.train: error: invalid config: trainer.lrr: unknown key (did you mean trainer.lr?)"
    ]
    assert (
        not (tmp_path / "run" / "checkpoints").exists() and not (tmp_path / "latest").exists()
    )  # Hydra's .hydra/ only


def test_a_policy_type_the_trainer_cannot_provide_is_refused():
    from herd.train import check_before_start

    cfg = _compose()
    OmegaConf.update(cfg, "policy.type", "nonesuch")
    with pytest.raises(ConfigError, match="policy.type: unknown policy type 'nonesuch'"):
        check_before_start(cfg)

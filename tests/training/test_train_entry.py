"""The Python entry point (`from herd import train`): the command's run folder, resume and extension; train.log."""

import json
import logging
from pathlib import Path

import pytest

from herd.training.run_logger import RUN_LOG, StepLines, run_log, tee_scalars
from herd.training.settings import ConfigError

TINY = (  # a SAM run of a few seconds: 10 warm-up steps, no evaluation
    "+experiment=sam",
    "env=small_empty",
    "trainer.learning_starts=10",
    "run.eval_every=0",
    "eval.episodes=0",
    "run.threads=1",
    "run.collector=sync",
    "run.log_every=10",
)


def test_train_runs_extends_and_logs_into_the_commands_run_folder(tmp_path, monkeypatch, capsys):
    from herd import train

    monkeypatch.chdir(tmp_path)
    run = train(*TINY, total_steps=10, progress_bar=False)
    assert run.summary["finished"] and run.summary["frames"] == 20 and run.summary["resumed_from"] is None
    assert run.path == Path("runs/sam") / run.path.name  # under the working folder, as the command's
    assert (run.path / ".hydra" / "overrides.yaml").is_file() and run.checkpoint.is_dir()
    record = json.loads((run.path / "run.json").read_text())
    assert "trainer.total_steps=10" in record["overrides"]
    log = (run.path / "train.log").read_text()
    assert "trainer.total_steps=10" in log and "config (resolved):" in log and "learning_starts: 10" in log
    assert "step 20: train/" in log  # a progress line per logged step, not only on the terminal
    capsys.readouterr()

    longer = train(*TINY, total_steps=20, progress_bar=False)  # more steps: the same folder trains on
    assert longer.path == run.path and longer.summary["frames"] == 30 and longer.summary["resumed_from"]
    assert "training on: started with trainer.total_steps=10, now 20" in capsys.readouterr().out
    assert "step 30: train/" in (run.path / "train.log").read_text()


def test_a_module_already_imported_is_still_callable_and_keywords_are_checked(tmp_path, monkeypatch):
    import herd
    import herd.train

    monkeypatch.chdir(tmp_path)
    assert herd.train is herd.train and callable(herd.train)
    with pytest.raises(ConfigError, match="no config key 'totl_steps'"):
        herd.train("+experiment=sam", totl_steps=5)
    with pytest.raises(ConfigError, match="trainer.totl_steps is not a config key; did you mean trainer.total_steps"):
        herd.train("+experiment=sam", "trainer.totl_steps=5")
    assert not (tmp_path / "runs").exists()


def test_overrides_in_keywords_are_written_in_hydras_grammar():
    from herd.train import _override_value

    assert [_override_value(v) for v in (True, None, 3, 0.5, "runs/sam/x", "two words", [1, "a"])] == [
        "true",
        "null",
        "3",
        "0.5",
        "runs/sam/x",
        "'two words'",
        "[1,a]",
    ]


def test_each_steps_scalars_make_one_line_and_evaluations_are_left_to_their_tables(tmp_path, caplog):
    class Logger:
        def __init__(self):
            self.got = []

        def log_scalar(self, name, value, step=None):
            self.got.append((name, value, step))

    logger = Logger()
    lines = tee_scalars(logger)
    with caplog.at_level(logging.INFO, logger=RUN_LOG.name):
        RUN_LOG.propagate = True  # for caplog
        logger.log_scalar("train/loss", 0.5, step=10)
        logger.log_scalar("train/epsilon", 1.0, step=10)
        logger.log_scalar("eval/dqn/small_empty/boxes_mean", 2.0, step=10)
        logger.log_scalar("train/loss", 0.25, step=20)
        lines.flush()
    assert len(logger.got) == 4  # the logger still gets every scalar
    assert [r.getMessage() for r in caplog.records] == [
        "step 10: train/loss 0.5, train/epsilon 1",
        "step 20: train/loss 0.25",
    ]
    assert isinstance(lines, StepLines)


def test_run_log_writes_the_overrides_and_the_resolved_config_to_train_log(tmp_path):
    from omegaconf import OmegaConf

    cfg = OmegaConf.create({"a": 1, "b": "${a}"})
    with run_log(tmp_path, cfg, ["a=1"]):
        RUN_LOG.info("inside")
        logging.getLogger("herd.training.x").info("a trainer's record")
    RUN_LOG.info("after: not in the file")
    text = (tmp_path / "train.log").read_text()
    assert "overrides (the changes to the experiment's defaults): a=1" in text and "b: 1" in text
    assert "inside" in text and "a trainer's record" in text and "after" not in text

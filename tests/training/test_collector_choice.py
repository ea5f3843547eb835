"""run.collector=auto: overlap on two or more cores for real runs, sync otherwise; a resumed run keeps its own."""

import json

import pytest
import torch

import herd.training.collector_choice as choice
from herd.training.collector_choice import AUTO_MIN_STEPS, choose_collector
from herd.training.dqn_trainer import DQNTrainer


@pytest.mark.parametrize(
    "setting, steps, cores, want",
    [
        ("auto", AUTO_MIN_STEPS, 2, "overlap"),
        ("auto", 60_000, 16, "overlap"),
        ("auto", 60_000, 1, "sync"),  # one core: a second process only adds switching
        ("auto", AUTO_MIN_STEPS - 1, 2, "sync"),  # a smoke test: the learner's start-up costs more than it saves
        ("sync", 60_000, 2, "sync"),  # an explicit choice is kept
        ("overlap", 10, 1, "overlap"),
    ],
)
def test_auto_overlaps_a_real_run_on_two_or_more_cores(setting, steps, cores, want):
    assert choose_collector(setting, steps, None, cores=cores) == want


@pytest.mark.parametrize(
    "saved, want",
    [({"run": {"collector": "sync"}}, "sync"), ({"run": {}}, "sync"), ({"run": {"collector": "overlap"}}, "overlap")],
)
def test_a_resumed_run_keeps_the_collector_its_checkpoint_records(saved, want):
    """A run started before auto existed (no key: sync) or on another machine does not switch loops mid-run."""
    assert choose_collector("auto", 60_000, saved, cores=2) == want
    assert choose_collector("auto", 60_000, saved, cores=1) == want


def test_the_trainer_records_what_auto_chose_and_gives_each_process_one_thread(
    tiny_config, one_torch_thread, tmp_path, monkeypatch
):
    monkeypatch.setattr(choice, "usable_cores", lambda: 2)
    monkeypatch.setattr(choice, "AUTO_MIN_STEPS", 10)  # a tiny run stands in for a long one
    torch.set_num_threads(2)
    cfg = tiny_config("run.collector=auto", "trainer.total_steps=40", "trainer.learning_starts=8", "run.threads=0")
    trainer = DQNTrainer(cfg, tmp_path)
    assert trainer.collector == "overlap" and trainer.learner is not None
    assert trainer.config["run"]["collector"] == "overlap"  # what each checkpoint's config.json records
    assert torch.get_num_threads() == 1 and trainer.learner.threads == 1  # not 2 + 2 threads on 2 cores


def test_auto_resumes_a_synchronous_run_synchronously(tiny_config, one_torch_thread, tmp_path, monkeypatch):
    """The run first trains with sync (one core, say), then resumes under auto on two cores: still sync."""
    common = ("trainer.learning_starts=8", "run.checkpoint_every=20", "run.threads=1")
    with DQNTrainer(tiny_config("trainer.total_steps=20", "run.collector=sync", *common), tmp_path) as first:
        first.run()
    saved = json.loads((first.checkpoints.latest() / "config.json").read_text())
    assert saved["run"]["collector"] == "sync"
    monkeypatch.setattr(choice, "usable_cores", lambda: 2)
    monkeypatch.setattr(choice, "AUTO_MIN_STEPS", 10)
    # the same run, now under auto
    resumed = DQNTrainer(tiny_config("trainer.total_steps=20", "run.collector=auto", *common), tmp_path)
    assert resumed.collector == "sync" and resumed.learner is None
    assert resumed.resumed_from is not None  # the config check passed: the run resumed

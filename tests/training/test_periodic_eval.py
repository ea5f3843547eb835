"""Periodic evaluation in isolation: option checks, the score's order, and leaving training untouched."""

import random
from pathlib import Path

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir

from herd.models import make_qnet
from herd.training import periodic_eval
from herd.training.dqn_trainer import DQNTrainer
from herd.training.periodic_eval import PeriodicEval, Score

CONF = str(Path(__file__).resolve().parents[2] / "conf")


def _compose(*overrides: str):
    with initialize_config_dir(version_base="1.3", config_dir=CONF):
        return compose("config", overrides=["+experiment=sam", "logger=none", *overrides])


def test_eval_seed_equal_to_the_test_seed_is_refused_at_start_up(tmp_path):
    cfg = _compose("run.eval_seed=1", "eval.seed=1")
    with pytest.raises(ValueError, match=r"run\.eval_seed \(1\) equals eval\.seed \(1\)"):
        DQNTrainer(cfg, tmp_path)
    assert not (tmp_path / "checkpoints").exists()


def test_more_boxes_win_then_a_shorter_distance():
    def score(boxes: float, distance: float) -> Score:
        return Score(0, boxes, distance, 1, ["small_empty"], 1000)

    assert score(0, 9).beats(None)
    assert score(2, 9).beats(score(1, 1)) and not score(1, 1).beats(score(2, 9))
    assert score(2, 3).beats(score(2, 4)) and not score(2, 4).beats(score(2, 4))  # strictly better only


def test_evaluation_restores_the_global_rngs_and_the_training_mode(monkeypatch):
    cfg = _compose("run.eval_episodes=2", "eval.layouts=[small_empty,small_columns]", "eval.workers=1")
    calls = []

    def fake_run_episodes(policy, env_cfg, layout, episodes, seed, **kwargs):
        calls.append((layout, episodes, seed))
        torch.rand(3), np.random.rand(3), random.random()  # an evaluation that draws from every global RNG
        return [{"boxes": 2.0, "distance": 4.0, "steps": 10, "reward": 1.0}] * episodes

    monkeypatch.setattr(periodic_eval, "run_episodes", fake_run_episodes)
    net = make_qnet("lite").train()
    torch.manual_seed(5), np.random.seed(5), random.seed(5)
    want = torch.rand(2), np.random.rand(2), random.random()
    torch.manual_seed(5), np.random.seed(5), random.seed(5)
    means, score = PeriodicEval(cfg, net, torch.device("cpu"))(step=30)
    assert (torch.rand(2).tolist(), np.random.rand(2).tolist(), random.random()) == (
        want[0].tolist(),
        want[1].tolist(),
        want[2],
    )
    assert net.training
    assert calls == [("small_empty", 2, 1000), ("small_columns", 2, 1000)]
    assert means == {"boxes": 2.0, "distance": 4.0, "steps": 10.0, "reward": 1.0}
    assert score == Score(30, 2.0, 4.0, 2, ["small_empty", "small_columns"], 1000)


def test_evaluation_in_workers_scores_as_the_serial_one_and_leaves_training_untouched(one_torch_thread):
    """Two workers play the episodes with a copy of the network; the global RNGs are not drawn here at all."""
    torch.manual_seed(0)
    net = make_qnet("lite").train()
    scores = {}
    for workers in (1, 2):
        cfg = _compose(
            "run.eval_episodes=2", "eval.layouts=[small_empty,small_columns]", f"eval.workers={workers}",
            "env.inactivity_cutoff=3",
        )  # fmt: skip
        validator = PeriodicEval(cfg, net, torch.device("cpu"))
        assert validator.workers == workers
        torch.manual_seed(5)
        want = torch.rand(2)
        torch.manual_seed(5)
        scores[workers] = validator(step=30)
        assert torch.equal(torch.rand(2), want) and net.training
    assert scores[2] == scores[1]
    assert scores[1][1].episodes == 2 and scores[1][0]["steps"] >= 3


def test_a_bad_worker_count_is_refused_at_start_up(tmp_path):
    with pytest.raises(ValueError, match="eval.workers must be a positive integer or 'auto', got 0"):
        DQNTrainer(_compose("eval.workers=0"), tmp_path)

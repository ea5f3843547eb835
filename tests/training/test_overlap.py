"""run.collector=overlap: the learner process, its lag, and the trainer's lifecycle in that mode."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from torchrl.data.replay_buffers import RandomSampler

from herd.io.checkpoint import load_checkpoint, resolve_checkpoint
from herd.models import make_qnet
from herd.training.double_dqn import make_double_dqn, random_batch
from herd.training.dqn_trainer import DQNTrainer
from herd.training.overlap import LearnerProcess, share_optimizer_state

SMALL_NET = {"widths": [8, 8, 8], "blocks": [0, 0, 0]}


def _dqn_and_buffer(seed: int = 0):
    torch.manual_seed(seed)
    dqn = make_double_dqn(make_qnet("lite", **SMALL_NET), target_update_every=3)
    buffer = TensorDictReplayBuffer(
        storage=LazyTensorStorage(64),
        sampler=RandomSampler(),
        batch_size=4,
        generator=torch.Generator().manual_seed(seed),
    )
    buffer.extend(random_batch(40, torch.Generator().manual_seed(seed)))
    return dqn, buffer


def test_the_learner_process_updates_the_shared_weights_exactly_as_updates_in_this_process(one_torch_thread):
    """Same batches, same numbers: Q-network, target copies (every 3 updates) and momentum, seen in place."""
    here, here_buffer = _dqn_and_buffer()
    share_optimizer_state(here.optimizer)  # what the learner does: zero momentum first (the same first step)
    there, there_buffer = _dqn_and_buffer()
    learner = LearnerProcess(there, there_buffer, threads=1)
    try:
        for updates in (1, 3, 2):
            learner.submit(updates)
            losses = learner.wait()
            want = [
                float(here.update(here_buffer.storage[here_buffer.sampler.sample(here_buffer.storage, 4)[0]]))
                for _ in range(updates)
            ]
            assert losses == want
        assert learner.wait() == []  # nothing in flight
    finally:
        learner.close()
    for a, b in zip(here.loss.parameters(), there.loss.parameters(), strict=True):
        assert torch.equal(a, b)
    assert here.updater.state_dict() == there.updater.state_dict()  # the target-copy counter came back
    assert here.loss.state_dict().keys() == there.loss.state_dict().keys()
    for key, value in here.loss.state_dict().items():  # target network included
        assert torch.equal(value, there.loss.state_dict()[key]), key


def test_a_learner_error_is_raised_in_the_trainer_with_its_traceback(one_torch_thread):
    dqn, buffer = _dqn_and_buffer()
    buffer.storage._storage = buffer.storage._storage.exclude("action")  # a batch the loss cannot use
    learner = LearnerProcess(dqn, buffer, threads=1)
    try:
        learner.submit(1)
        with pytest.raises(RuntimeError, match="(?s)the learner process failed:.*AttributeError"):
            learner.wait()
    finally:
        learner.close()


def test_a_learner_that_fails_to_start_raises_its_own_error_and_closes_cleanly(monkeypatch):
    """A spawn that fails (e.g. a script without the __main__ guard) once surfaced as an AttributeError of close()."""
    import multiprocessing.context

    def refuse(self):
        raise RuntimeError("no new process here")

    monkeypatch.setattr(multiprocessing.context.SpawnProcess, "start", refuse)
    dqn, buffer = _dqn_and_buffer()
    learner = LearnerProcess(dqn, buffer, threads=1)
    with pytest.raises(RuntimeError, match="no new process here"):
        learner.submit(1)
    learner.close()  # nothing started: nothing to stop, no error


def test_a_second_round_before_waiting_is_refused(one_torch_thread):
    dqn, buffer = _dqn_and_buffer()
    learner = LearnerProcess(dqn, buffer, threads=1)
    try:
        learner.submit(1)
        with pytest.raises(RuntimeError, match="still running"):
            learner.submit(1)
        learner.wait()
    finally:
        learner.close()


OVERLAP = ("run.collector=overlap", "run.threads=1", "trainer.total_steps=40", "trainer.learning_starts=8")


def test_the_actor_acts_one_update_round_behind_the_learner(tiny_config, one_torch_thread, tmp_path):
    """While a round of updates is in flight, the acting copy holds the weights learned up to the round
    before, and each round does change them: the actor is exactly one round behind."""
    trainer = DQNTrainer(tiny_config(*OVERLAP), tmp_path)
    drained, lags = [], []
    drain = trainer._drain

    def drain_and_record() -> list[float]:
        losses = drain()
        drained.append([p.detach().clone() for p in trainer.net.parameters()])  # the learner is idle here
        return losses

    def check(frames: int) -> None:
        if trainer.learner.busy:
            acting = list(trainer.act_net.parameters())
            lags.append(all(torch.equal(a, b) for a, b in zip(acting, drained[-1], strict=True)))

    trainer._drain = drain_and_record
    trainer.step_callbacks.append(check)
    with trainer:
        result = trainer.run()
    assert result["finished"] and trainer.updates == 40
    assert len(lags) >= 30 and all(lags)
    pairs = zip(drained, drained[1:], strict=False)
    changed = [any(not torch.equal(a, b) for a, b in zip(x, y, strict=True)) for x, y in pairs]
    assert sum(changed) >= 39  # every round moved the weights (the warm-up's drains have nothing in flight)


def test_overlapped_training_evaluates_keeps_best_and_stops_on_the_wall_limit(
    tiny_config, logged_scalar, one_torch_thread, tmp_path
):
    cfg = tiny_config(*OVERLAP, "run.eval_every=10", "run.eval_episodes=1", "env.inactivity_cutoff=3")
    with DQNTrainer(cfg, tmp_path) as trainer:
        assert trainer.run()["finished"]
    assert (tmp_path / "checkpoints" / "best" / "score.json").is_file()
    assert logged_scalar(tmp_path, "val/boxes") and logged_scalar(tmp_path, "train/loss")
    stopped = tmp_path / "stopped"
    with DQNTrainer(tiny_config(*OVERLAP, "run.max_wall_minutes=0.0001"), stopped) as trainer:
        result = trainer.run()
    assert not result["finished"] and result["frames"] < 48
    with DQNTrainer(tiny_config(*OVERLAP, "run.max_wall_minutes=0.0001"), stopped) as trainer:
        assert trainer.resumed_from is not None


@pytest.mark.slow  # about 20 s on an idle machine; the one-env tests above cover the learner itself
def test_overlapped_training_with_two_envs(tiny_config, one_torch_thread, tmp_path):
    with DQNTrainer(tiny_config(*OVERLAP, "run.num_envs=2"), tmp_path) as trainer:
        result = trainer.run()
    assert result["finished"] and result["frames"] >= 48 and trainer.updates == result["frames"] - 8


TINY = [
    "+experiment=sam",
    "env=small_empty",
    "trainer.total_steps=100",
    "trainer.learning_starts=16",
    "trainer.batch_size=4",
    "trainer.buffer_size=64",
    "run.checkpoint_every=24",
    "run.log_every=20",
    "run.collector=overlap",
    "run.threads=1",
    "env.inactivity_cutoff=6",
    "eval.episodes=0",
    "logger=csv",
    "run.progress_bar=false",
]
ENV = {**os.environ, "RL_LOGGING_LEVEL": "WARNING", "WANDB_MODE": "disabled"}


def _train(run_dir: Path) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "herd.train", *TINY, f"hydra.run.dir={run_dir}"]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=ENV)


def _weights(run_dir: Path) -> dict[str, torch.Tensor]:
    state, _ = load_checkpoint(resolve_checkpoint(run_dir))
    assert state["counters"]["frames"] == 116
    return state["qnet"]


def test_overlapped_runs_repeat_bit_for_bit_and_a_killed_one_resumes_to_the_same_weights(tmp_path):
    first, second = _train(tmp_path / "a"), _train(tmp_path / "b")  # side by side: timing must not matter
    for proc in (first, second):
        out, _ = proc.communicate(timeout=300)
        assert proc.returncode == 0, out
    want = _weights(tmp_path / "a")
    for key, value in _weights(tmp_path / "b").items():
        assert torch.equal(want[key], value), key

    killed = tmp_path / "killed"
    proc = _train(killed)
    pointer, deadline = killed / "checkpoints" / "last", time.time() + 300
    while not pointer.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL, "the run finished before it could be killed"
    again = _train(killed)
    out, _ = again.communicate(timeout=300)
    assert again.returncode == 0, out
    assert json.loads(next(line for line in out.splitlines() if line.startswith('{"frames"')))["resumed_from"]
    for key, value in _weights(killed).items():
        assert torch.equal(want[key], value), key

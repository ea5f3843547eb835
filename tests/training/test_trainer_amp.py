"""bf16 in the trainer goes through DoubleDQN's autocast (forward and loss only); exploration on the device."""

from pathlib import Path

import torch
from hydra import compose, initialize_config_dir

from herd.policies import q_actor
from herd.training.double_dqn import random_batch
from herd.training.dqn_trainer import DQNTrainer

CONF = str(Path(__file__).resolve().parents[2] / "conf")


def _compose(*overrides: str):
    with initialize_config_dir(version_base="1.3", config_dir=CONF):
        return compose(
            "config",
            overrides=["+experiment=sam", "logger=none", "trainer.batch_size=4", "trainer.buffer_size=16", *overrides],
        )


def _autocast_state() -> tuple[bool, torch.dtype | None]:
    enabled = torch.is_autocast_enabled("cpu")
    return enabled, torch.get_autocast_dtype("cpu") if enabled else None


def test_bf16_autocasts_the_forward_passes_and_the_loss_but_not_the_step(tmp_path, monkeypatch):
    trainer = DQNTrainer(_compose("run.bf16=true", "device=cpu"), tmp_path)
    trainer.buffer.extend(random_batch(8, torch.Generator().manual_seed(0)))
    seen: dict[str, list] = {"net": [], "loss": [], "clip": [], "step": []}
    trainer.net.register_forward_pre_hook(lambda *_: seen["net"].append(_autocast_state()))
    trainer.dqn.loss.register_forward_hook(lambda *_: seen["loss"].append(_autocast_state()))
    clip, step = torch.nn.utils.clip_grad_norm_, trainer.dqn.optimizer.step

    def spy_clip(*args, **kwargs):
        seen["clip"].append(_autocast_state())
        return clip(*args, **kwargs)

    def spy_step(*args, **kwargs):
        seen["step"].append(_autocast_state())
        return step(*args, **kwargs)

    monkeypatch.setattr(torch.nn.utils, "clip_grad_norm_", spy_clip)
    monkeypatch.setattr(trainer.dqn.optimizer, "step", spy_step)
    losses = trainer.learn(2)
    assert len(losses) == 2 and all(torch.isfinite(torch.tensor(losses)))
    bf16 = (True, torch.bfloat16)
    assert len(seen["net"]) >= 4 and set(seen["net"]) == {bf16}  # online and target passes, both updates
    assert seen["loss"] == [bf16, bf16]
    assert seen["clip"] == seen["step"] == [(False, None), (False, None)]
    assert trainer.dqn.amp_dtype == torch.bfloat16 and trainer.net.head.weight.dtype == torch.float32


def test_without_bf16_nothing_is_autocast(tmp_path):
    trainer = DQNTrainer(_compose("device=cpu"), tmp_path)
    trainer.buffer.extend(random_batch(8, torch.Generator().manual_seed(0)))
    seen = []
    trainer.net.register_forward_pre_hook(lambda *_: seen.append(_autocast_state()))
    trainer.learn(1)
    assert seen and set(seen) == {(False, None)} and trainer.dqn.amp_dtype is None


def test_exploration_is_built_on_the_trainer_device(tmp_path, monkeypatch):
    built = []
    real = q_actor.EGreedyModule

    def spy(*args, **kwargs):
        built.append(kwargs)
        return real(*args, **kwargs)

    monkeypatch.setattr(q_actor, "EGreedyModule", spy)
    trainer = DQNTrainer(_compose("device=cpu"), tmp_path)
    assert len(built) == 1 and built[0].get("device") == trainer.device == torch.device("cpu")


def test_channels_last_applies_on_the_cpu(tmp_path):
    trainer = DQNTrainer(_compose("run.channels_last=true", "device=cpu"), tmp_path)
    assert trainer.net.channels_last
    assert trainer.net.stem_conv.weight.is_contiguous(memory_format=torch.channels_last)
    trainer.buffer.extend(random_batch(8, torch.Generator().manual_seed(0)))
    trainer.learn(1)
    assert trainer.net.stem_conv.weight.is_contiguous(memory_format=torch.channels_last)  # the step keeps it


def test_channels_last_is_off_by_default(tmp_path):
    trainer = DQNTrainer(_compose("device=cpu"), tmp_path)
    assert not trainer.net.channels_last and trainer.net.stem_conv.weight.is_contiguous()

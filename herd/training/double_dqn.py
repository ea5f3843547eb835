"""The Double DQN algorithm of the reference (§8) from TorchRL parts: loss, target updater, optimiser, update.

The acting side (the greedy Q actor and its epsilon-greedy wrapper) lives in herd.policies.q_actor.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from torch import nn
from torchrl.modules import QValueActor
from torchrl.objectives import DQNLoss, HardUpdate, ValueEstimators

from herd.envs.specs import DISCOUNT_STEPS_KEY
from herd.models.spatial_qnet import OBS_SHAPE
from herd.policies.q_actor import make_qvalue_actor
from herd.world.config import NUM_ACTIONS


def hard_update_interval(k: int) -> int:
    """HardUpdate copies on its (interval+1)-th step() call, so pass k-1 to copy every k updates."""
    if int(k) != k or k < 1:
        raise ValueError(f"target copy period must be a positive integer, got {k}")
    return int(k) - 1


@dataclass
class DoubleDQN:
    """All one update needs: `update(batch)` runs loss, backward, clipping, the SGD step, the target step."""

    actor: QValueActor
    loss: DQNLoss
    updater: HardUpdate
    optimizer: torch.optim.Optimizer
    grad_clip: float
    amp_dtype: torch.dtype | None = None  # e.g. torch.bfloat16: autocast the forward passes and loss, not the step

    def update(self, batch: TensorDictBase) -> torch.Tensor:
        """One gradient step on a sampled batch (the loss writes `td_error` into it); returns the loss."""
        amp = contextlib.nullcontext()
        if self.amp_dtype is not None:
            amp = torch.autocast(batch["observation"].device.type, dtype=self.amp_dtype)
        with amp:
            loss = self.loss(batch)["loss"]
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(self.loss.parameters(), self.grad_clip)
        self.optimizer.step()
        self.updater.step()
        return loss.detach()


def compile_qnet(dqn: DoubleDQN) -> None:
    """torch.compile the Q-network the loss calls (in place: the loss, actor and optimizer keep it).

    On this 2-core CPU the lite update at batch 32 ran about 16 % faster compiled (experiments/train_speed);
    the target network's parameters are swapped in as graph inputs, so it compiles once per input shape.
    """
    from herd.models.spatial_qnet import SpatialQNet

    for module in dqn.actor.modules():
        if isinstance(module, SpatialQNet):
            module.compile()


def make_double_dqn(
    net: nn.Module,
    gamma: float = 0.99,
    target_update_every: int = 1000,
    lr: float = 0.01,
    momentum: float = 0.9,
    weight_decay: float = 1e-4,
    grad_clip: float = 10.0,
    amp_dtype: torch.dtype | None = None,
) -> DoubleDQN:
    """Reference Double DQN (§8): smooth-L1 TD(0), target net at the online argmax, hard copy every K."""
    actor = make_qvalue_actor(net)
    loss = DQNLoss(actor, loss_function="smooth_l1", delay_value=True, double_dqn=True)
    loss.make_value_estimator(ValueEstimators.TD0, gamma=gamma)
    # TD0 discounts by gamma ** steps_to_next_obs (reference: 0.99 ** (robot distance / 2.5))
    loss.value_estimator.set_keys(steps_to_next_obs=DISCOUNT_STEPS_KEY)
    updater = HardUpdate(loss, value_network_update_interval=hard_update_interval(target_update_every))
    opt = torch.optim.SGD(loss.parameters(), lr=lr, momentum=momentum, weight_decay=weight_decay)
    return DoubleDQN(actor, loss, updater, opt, grad_clip, amp_dtype)


def random_batch(batch_size: int, generator: torch.Generator | None = None) -> TensorDictBase:
    """A replay-buffer-shaped batch of random transitions (uint8 maps), for benchmarks and tests."""
    b, g = batch_size, generator

    def obs() -> torch.Tensor:
        return torch.randint(0, 256, (b, *OBS_SHAPE), dtype=torch.uint8, generator=g)

    done = torch.rand(b, 1, generator=g) < 0.1
    nxt = {
        "observation": obs(),
        "reward": torch.randn(b, 1, generator=g),
        "done": done,
        "terminated": done.clone(),
        "steps_to_next_obs": torch.rand(b, 1, generator=g) * 8,
    }
    action = torch.randint(0, NUM_ACTIONS, (b,), generator=g)
    return TensorDict({"observation": obs(), "action": action, "next": nxt}, batch_size=[b])

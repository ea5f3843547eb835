"""The spatial Q actor (greedy over the 9216 pixels of the action map) and its epsilon-greedy wrapper."""

from __future__ import annotations

import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.data import Categorical
from torchrl.modules import EGreedyModule, QValueActor

from herd.world.config import NUM_ACTIONS


def make_qvalue_actor(net: nn.Module) -> QValueActor:
    """Greedy actor: reads `observation`, writes `action`, `action_value` and `chosen_action_value`."""
    module = TensorDictModule(net, in_keys=["observation"], out_keys=["action_value"])
    return QValueActor(module, spec=Categorical(NUM_ACTIONS))


def make_egreedy_policy(
    actor: QValueActor,
    eps_init: float,
    eps_end: float,
    annealing_steps: int,
    device: torch.device | str = "cpu",
) -> tuple[TensorDictSequential, EGreedyModule]:
    """(actor followed by epsilon-greedy, the epsilon module): `module.step(n)` anneals epsilon linearly.

    The module lives on the actor's device, so its epsilon and random actions meet the actor's there.
    Under `set_exploration_type(DETERMINISTIC)` it is the greedy actor.
    """
    egreedy = EGreedyModule(
        spec=Categorical(NUM_ACTIONS),
        eps_init=eps_init,
        eps_end=eps_end,
        annealing_num_steps=annealing_steps,
        action_key="action",
        device=device,
    )
    return TensorDictSequential(actor, egreedy), egreedy

"""The random-goal baseline: a uniformly random pixel of the action map each step, from its own generator."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from herd.world.config import NUM_ACTIONS


class RandomGoalPolicy(TensorDictModuleBase):
    """Writes `action` (one pixel per env of the batch) from a seeded generator, so runs repeat exactly.

    Its draws do not touch torch's global RNG, so it never shifts the randomness of anything beside it.
    """

    in_keys = ["observation"]
    out_keys = ["action"]
    env_low_level = "spfa"  # it writes no path: the shortest path drives to its goal in any run's env

    def __init__(self, seed: int = 0) -> None:
        super().__init__()
        self.generator = torch.Generator().manual_seed(int(seed))

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        shape = tensordict.batch_size
        action = torch.randint(0, NUM_ACTIONS, shape, generator=self.generator)
        tensordict.set("action", action.to(tensordict.device or "cpu"))
        return tensordict

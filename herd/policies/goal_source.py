"""Goal sources for demonstrations: a trained spatial Q policy's goals (reference §11), or heuristic ones.

`make_goal_source(world_cfg, checkpoint, epsilon, rng)` is what herd.collect and the demonstrator
benchmarks draw goals from. With a checkpoint, the goal is the one its policy picks, epsilon-greedy: the
last shortest-path waypoint of the chosen pixel. Without one, herd.data.goals' heuristic goals, drawn
to resemble a trained policy's (that module says how).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from tensordict import TensorDict

from herd.data.goals import GoalSource, HeuristicGoals
from herd.policies.registry import load_policy
from herd.world.config import NUM_ACTIONS
from herd.world.world import BoxDeliveryWorld


def make_goal_source(world_cfg: Any, checkpoint: str | None, epsilon: float, rng: np.random.Generator) -> GoalSource:
    """goal = source(world): the checkpoint's epsilon-greedy spatial Q policy, or heuristic goals.

    `world_cfg` is the collection's world config; a checkpoint's policy is used as trained, whatever
    room it was trained in (the reference used the HeRD policy of the large rooms in large_empty).
    """
    if not 0.0 <= epsilon <= 1.0:
        raise ValueError(f"epsilon must lie in [0, 1], got {epsilon!r}")
    if checkpoint:
        return PolicyGoals(checkpoint, epsilon, rng)
    return HeuristicGoals(epsilon, rng)


class PolicyGoals:
    """The goal of a trained spatial Q policy, epsilon-greedy (reference §11: epsilon 0.1)."""

    def __init__(self, checkpoint: str, epsilon: float, rng: np.random.Generator) -> None:
        loaded = load_policy(checkpoint)  # the acting module (writes `action`) and the checkpoint's config
        self.actor, self.config = loaded.module, loaded.config
        self.checkpoint = str(checkpoint)
        self.epsilon, self.rng = epsilon, rng
        self.last_action: int | None = None
        self.last_kind: str | None = None  # "policy" or "epsilon", for measurements

    def __call__(self, world: BoxDeliveryWorld) -> np.ndarray:
        self.last_kind = "epsilon" if self.rng.random() < self.epsilon else "policy"
        if self.last_kind == "epsilon":
            action = int(self.rng.integers(NUM_ACTIONS))
        else:
            obs = torch.from_numpy(world.observe()["observation"])
            with torch.no_grad():
                action = int(self.actor(TensorDict({"observation": obs}, batch_size=[]))["action"])
        self.last_action = action
        return world.action_path(action)[-1].copy()  # the last shortest-path waypoint of the pixel

"""TorchRL specs of BoxDeliveryEnv: every key the env reads or writes, with its shape and dtype."""

from __future__ import annotations

import torch
from torchrl.data import Bounded, Categorical, Composite, Unbounded

from herd.world.config import LOCAL_MAP_PIXELS, NUM_ACTIONS
from herd.world.rewards import TERMS

LOW_LEVEL_MODES = ("spfa", "diffusion", "herd")
MAX_WAYPOINTS = 32  # the diffusion policy's horizon (reference §10)
STATE_SIZE = 24
REWARD_TERMS = TERMS  # one list: the world's reward terms, in its order
# Written by every step; zero at reset so that the observation spec holds at both.
STEP_FLOAT_KEYS = ("steps_to_next_obs", "robot_distance", "odometry")
STEP_COUNT_KEYS = ("boxes_delivered", "boxes_total", "teleports")  # teleports: stuck boxes moved out of statics
# What the feasibility pipeline did to this step's given path (zero when none ran: spfa, the shortest path
# of herd, env.feasibility=false): waypoints projected, waypoints removed (pruned or unreachable),
# segments repaired by a shortest path, segments of the executed path still not free in the thin c-space.
FEASIBILITY_KEYS = ("projected_waypoints", "pruned_waypoints", "repaired_segments", "blocked_segments")
STEP_KEYS = (*STEP_FLOAT_KEYS, *STEP_COUNT_KEYS, *FEASIBILITY_KEYS, "collision", "reward_terms")
# Where a value estimator finds a transition's discount exponent (gamma ** steps): the root copy of
# steps_to_next_obs belongs to the previous transition, so point TD0 at the "next" one.
DISCOUNT_STEPS_KEY = ("next", "steps_to_next_obs")


def _flag() -> Categorical:
    return Categorical(2, shape=(1,), dtype=torch.bool)


def observation_spec(pixels_shape: tuple[int, int, int] | None = None) -> Composite:
    """Map, low-dimensional state, pose, the step-only outputs and, on request, an RGB frame."""
    side = LOCAL_MAP_PIXELS
    spec = Composite(
        observation=Bounded(0, 255, shape=(4, side, side), dtype=torch.uint8),
        state=Unbounded(shape=(STATE_SIZE,), dtype=torch.float32),
        robot_pose=Unbounded(shape=(3,), dtype=torch.float32),
        **{k: Unbounded(shape=(1,), dtype=torch.float32) for k in STEP_FLOAT_KEYS},
        **{k: Unbounded(shape=(1,), dtype=torch.int64) for k in (*STEP_COUNT_KEYS, *FEASIBILITY_KEYS)},
        collision=_flag(),
        reward_terms=Composite({k: Unbounded(shape=(1,), dtype=torch.float32) for k in REWARD_TERMS}),
    )
    if pixels_shape is not None:
        spec["pixels"] = Bounded(0, 255, shape=pixels_shape, dtype=torch.uint8)
    return spec


def action_spec(with_waypoints: bool) -> Composite:
    """The pixel index; plus the low-level policy's path (world frame) when the mode can execute one."""
    spec = Composite(action=Categorical(NUM_ACTIONS, shape=(), dtype=torch.int64))
    if with_waypoints:
        spec["waypoints"] = Unbounded(shape=(MAX_WAYPOINTS, 2), dtype=torch.float32)
        spec["waypoints_valid"] = Categorical(2, shape=(MAX_WAYPOINTS,), dtype=torch.bool)
    return spec


def done_spec() -> Composite:
    return Composite(done=_flag(), terminated=_flag(), truncated=_flag())


def reward_spec() -> Unbounded:
    return Unbounded(shape=(1,), dtype=torch.float32)

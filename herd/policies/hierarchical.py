"""HeRD's hierarchical policy (reference §9): the Q actor picks a pixel, and per env the low level is the
shortest path when that path pushes a box, else a diffusion path to the pixel's goal.

    policy = make_herd_policy(make_qvalue_actor(qnet), DiffusionPathPolicy.from_state(...), env=env)
    env.rollout(500, policy)            # env = make_env(..., low_level="herd"), a ParallelEnv of them, ...

The box-in-path test needs the world (its shortest path and box polygons), which lives in the env, in
ParallelEnv workers' processes too. So the test is asked of the env before the step (ShortestPathRouter,
one small query per step; the env keeps the answer for its step), and the diffusion model is sampled only
for the rows whose step takes the diffusion path, batched over those rows. Rows that push get no path
(`waypoints_valid` all false) and the env (`low_level='herd'`) runs its shortest path for them.

The router is bound to an env, not saved with the policy: `bind_env(policy, env)` binds every
HierarchicalLowLevel inside any composition (herd.evaluation and the trainer do it for the env they run).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase, TensorDictSequential
from torch import nn
from torchrl.envs import EnvBase, ParallelEnv, SerialEnv

from herd.envs.box_delivery import BoxDeliveryEnv
from herd.envs.specs import MAX_WAYPOINTS
from herd.policies.binding import bind_env, unwrap_env
from herd.policies.diffusion_path import DiffusionPathPolicy, episode_starts, pixel_goals
from herd.world.config import NUM_ACTIONS

__all__ = ["ROUTE_KEY", "HierarchicalLowLevel", "ShortestPathRouter", "bind_env", "low_levels", "make_herd_policy"]
ROUTE_KEY = "shortest_path_pushes"  # [*B] bool written by the policy: true where the env runs its shortest path


class ShortestPathRouter:
    """`router(actions [n]) -> [n] bool`: does each row's shortest path push a box? Asked of the env's worlds.

    Works with a BoxDeliveryEnv, a SerialEnv of them, herd.envs.make_parallel_env's ParallelEnv (its
    workers know their rows), and any TransformedEnv over these.
    """

    def __init__(self, env: EnvBase) -> None:
        base = unwrap_env(env)
        if isinstance(base, SerialEnv):
            subs = [unwrap_env(e) for e in base._envs]  # SerialEnv keeps its envs in this process
            if not all(isinstance(e, BoxDeliveryEnv) for e in subs):
                raise TypeError("ShortestPathRouter: every env of the SerialEnv must be a BoxDeliveryEnv")
            self._ask = lambda actions: [e.shortest_path_pushes(a) for e, a in zip(subs, actions, strict=True)]
            self.size = len(subs)
        elif isinstance(base, ParallelEnv):
            self._ask = lambda actions: _ask_workers(base, actions)
            self.size = int(base.num_workers)
        elif isinstance(base, BoxDeliveryEnv):
            self._ask = lambda actions: [base.shortest_path_pushes(actions[0])]
            self.size = 1
        else:
            raise TypeError(
                f"ShortestPathRouter needs a BoxDeliveryEnv (or a batch of them), got {type(base).__name__}"
            )
        self.env = env

    def __call__(self, actions: torch.Tensor) -> torch.Tensor:
        actions = actions.reshape(-1)
        if actions.numel() != self.size:
            raise ValueError(f"ShortestPathRouter: {actions.numel()} actions for an env of {self.size} rows")
        if ((actions < 0) | (actions >= NUM_ACTIONS)).any():
            raise ValueError(f"action must be a pixel index in 0..{NUM_ACTIONS - 1}, got {actions.tolist()}")
        return torch.tensor(self._ask([int(a) for a in actions.tolist()]), dtype=torch.bool)


def _ask_workers(env: ParallelEnv, actions: list[int]) -> list[bool]:
    """One dispatched call: every worker gets every action and answers for its own `batch_row`."""
    if env.is_closed:
        raise RuntimeError("ShortestPathRouter: the ParallelEnv is not started; reset it first")
    answers = env.pushes_in_batch(actions)
    rows = [row for row, _ in answers]
    if rows != list(range(len(actions))):
        raise RuntimeError(
            f"ShortestPathRouter: the ParallelEnv's workers answered for rows {rows}, not 0..{len(actions) - 1}; "
            "build it with herd.envs.make_parallel_env, which tells each worker its row"
        )
    return [bool(pushes) for _, pushes in answers]


class HierarchicalLowLevel(TensorDictModuleBase):
    """Reads `action`, `state`, `robot_pose` (and `is_init`/`step_count` for per-episode noise); writes
    `shortest_path_pushes` [*B], `goal` [*B, 2], `waypoints` [*B, 32, 2] and `waypoints_valid` [*B, 32].

    Rows that push keep no waypoints (all invalid), so the env takes its shortest path; the others get
    the diffusion path to their pixel's goal, sampled in one batch. `samples` counts the rows sampled,
    `calls` the rows seen (what the trainer logs as the diffusion fraction).
    """

    in_keys = ["action", "state", "robot_pose"]
    out_keys = [ROUTE_KEY, "goal", "waypoints", "waypoints_valid"]
    binds_to_env = True  # herd.policies.binding.bind_env gives it its router
    env_low_level = "herd"

    def __init__(
        self,
        path_policy: DiffusionPathPolicy,
        router: ShortestPathRouter | None = None,
        pose_decimals: int | None = 2,
    ) -> None:
        super().__init__()
        self.path_policy = path_policy
        self.router = router
        self.pose_decimals = pose_decimals
        path_policy.pose_decimals = pose_decimals  # the path starts where the pixel's goal was planned from
        self.samples = self.calls = 0

    def bind(self, env: EnvBase) -> HierarchicalLowLevel:
        self.router = ShortestPathRouter(env)
        return self

    @torch.no_grad()
    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        if self.router is None:
            raise RuntimeError(
                "HierarchicalLowLevel has no env to ask whether a shortest path pushes a box: "
                "bind it first (herd.policies.hierarchical.bind_env(policy, env))"
            )
        batch = tensordict.batch_size
        n = batch.numel()
        action = tensordict.get("action").reshape(n)
        pose = tensordict.get("robot_pose").reshape(n, 3)
        state = tensordict.get("state").reshape(n, -1)
        goal = pixel_goals(action, pose, state, self.pose_decimals)
        generators = self.path_policy.row_generators(n, episode_starts(tensordict, n))  # every row, every step
        pushes = self.router(action.cpu())
        waypoints = torch.zeros(n, MAX_WAYPOINTS, 2)
        valid = torch.zeros(n, MAX_WAYPOINTS, dtype=torch.bool)
        rows = (~pushes).nonzero().reshape(-1)
        if rows.numel():
            idx = rows.tolist()
            paths = self.path_policy.paths(state[rows], goal[rows], pose[rows], [generators[i] for i in idx])
            horizon = paths.shape[1]
            waypoints[rows, :horizon] = paths.cpu()
            valid[rows, :horizon] = True
        self.samples += len(rows)
        self.calls += n
        device = tensordict.device or tensordict.get("state").device
        tensordict.set(ROUTE_KEY, pushes.reshape(batch).to(device))
        tensordict.set("goal", goal.reshape(*batch, 2).to(device))
        tensordict.set("waypoints", waypoints.reshape(*batch, MAX_WAYPOINTS, 2).to(device))
        tensordict.set("waypoints_valid", valid.reshape(*batch, MAX_WAYPOINTS).to(device))
        return tensordict


def make_herd_policy(
    high_level: TensorDictModuleBase | Sequence[TensorDictModuleBase],
    path_policy: DiffusionPathPolicy,
    env: EnvBase | None = None,
    pose_decimals: int | None = 2,
) -> TensorDictSequential:
    """The Q actor (optionally followed by exploration, e.g. [actor, EGreedyModule]) then HeRD's low level.

    Use it with an env built with `low_level='herd'`; `env` binds the router now (else: bind_env later).
    """
    modules = list(high_level) if isinstance(high_level, Sequence) else [high_level]
    low = HierarchicalLowLevel(path_policy, ShortestPathRouter(env) if env is not None else None, pose_decimals)
    return TensorDictSequential(*modules, low)


def low_levels(policy: nn.Module) -> list[HierarchicalLowLevel]:
    """The HierarchicalLowLevel modules inside a policy (none for a plain Q actor)."""
    return [m for m in policy.modules() if isinstance(m, HierarchicalLowLevel)]

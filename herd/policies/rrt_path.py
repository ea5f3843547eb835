"""The RRT* baseline's low level (reference §12, policy type `rrt`): HeRD with RRT* in place of diffusion.

The authors' baseline (`benchmark/rrt/herd_policy_with_sampling_planner.py`) keeps HeRD's hierarchy: the
Q-network picks the pixel, the shortest path is executed when it passes through a box, and otherwise a
planner draws the path to the pixel's goal, which then goes through the diffusion path's feasibility
functions (projection, pruning, repair). Only the planner changes: RRT* (herd.policies.rrt_star) instead
of the diffusion model. Here the env (`low_level='herd'`) runs the shortest path and the feasibility
pipeline, as it does for HeRD; this module answers the routing question on the env's world and plans.

    policy = make_rrt_policy(make_qvalue_actor(qnet), env=env)      # env = make_env(..., low_level="herd")
    env.rollout(500, policy)

The planner plans on the world (its c-space, boxes, receptacle), so the module runs in the process that
holds the world: a BoxDeliveryEnv, possibly inside TransformedEnvs, not a ParallelEnv.

What the authors' code, as committed, does instead: it hands the planner `env.configuration_space`, in
which 1 means free, as an occupancy map in which 1 means blocked. Every start then reads as "in
collision" and their planner returns its fallback, a straight line of 32 points from the robot to the goal
(in pixel cells), before the feasibility functions; no tree is grown. This module implements the planner
they describe (an RRT* over the free space), not that accident; `straight=True` reproduces the accident.

Start and goal outside the c-space (the robot or the clipped goal within the robot radius of a wall) are
planned from and to their nearest free pixel, and the exact points are put back at the ends of the path;
the env's feasibility pipeline then checks those end segments like any other. In obstacle mode, boxes
whose disc holds the start or the goal (the robot touching a box it has just pushed) are left out.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase, TensorDictSequential
from torchrl.envs import EnvBase

from herd.envs.box_delivery import BoxDeliveryEnv
from herd.envs.specs import MAX_WAYPOINTS
from herd.policies.binding import unwrap_env
from herd.policies.hierarchical import ROUTE_KEY
from herd.policies.rrt_star import OccupancyGrid, PlanningError, RRTStar, RRTStarSettings, resample_path
from herd.world.world import BoxDeliveryWorld


class RRTLowLevel(TensorDictModuleBase):
    """Reads `action` (and `is_init` / `step_count` for per-episode seeds); writes `shortest_path_pushes`,
    `goal`, `waypoints` (32, 2) and `waypoints_valid` (32,).

    Where the pixel's shortest path pushes a box, no waypoint is valid and the env runs its shortest path;
    otherwise the waypoints are the RRT* path to the pixel's goal. Each plan draws from its own generator,
    seeded from (seed, episode, step), so an episode replays alike whatever ran before it. Counters:
    `calls`, `planned`, `reached` (the goal within tolerance), `failed` (PlanningError: a straight line),
    `plan_seconds`.
    """

    in_keys = ["action"]
    out_keys = [ROUTE_KEY, "goal", "waypoints", "waypoints_valid"]
    binds_to_env = True  # herd.policies.binding.bind_env gives it its env
    env_low_level = "herd"

    def __init__(
        self,
        settings: RRTStarSettings | None = None,
        seed: int = 0,
        env: EnvBase | None = None,
        straight: bool = False,
    ) -> None:
        super().__init__()
        self.settings = settings or RRTStarSettings()
        if self.settings.horizon > MAX_WAYPOINTS:
            raise ValueError(f"rrt.horizon={self.settings.horizon} exceeds the env's {MAX_WAYPOINTS} waypoints")
        self.seed = int(seed)
        self.straight = bool(straight)
        self.env: BoxDeliveryEnv | None = None
        self._planner: RRTStar | None = None
        self._planner_of: object | None = None  # the world.planner (one per reset) the planner was built for
        self.episode, self.step_in_episode = -1, 0
        self.calls = self.planned = self.reached = self.failed = 0
        self.plan_seconds = 0.0
        if env is not None:
            self.bind(env)

    def bind(self, env: EnvBase) -> RRTLowLevel:
        base = unwrap_env(env)
        if not isinstance(base, BoxDeliveryEnv):
            raise ValueError(
                "RRTLowLevel plans on the env's world, so it needs a BoxDeliveryEnv in this process; "
                f"got {type(base).__name__}"
            )
        if base.low_level != "herd":
            raise ValueError(
                f"RRTLowLevel routes as HeRD does: build the env with low_level='herd', not {base.low_level!r}"
            )
        self.env = base
        return self

    @torch.no_grad()
    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        if tensordict.batch_dims:
            raise ValueError(f"RRTLowLevel acts on one env (batch_size ()), got {tensordict.batch_size}")
        if self.env is None:
            raise RuntimeError("RRTLowLevel has no env: give it one, or bind_env(policy, env)")
        self._count_step(tensordict)
        action = int(tensordict.get("action").reshape(-1)[0])
        world = self.env.world
        pushes = self.env.shortest_path_pushes(action)
        goal = world.goal_from_action(action)
        waypoints = torch.zeros(MAX_WAYPOINTS, 2)
        valid = torch.zeros(MAX_WAYPOINTS, dtype=torch.bool)
        if not pushes:
            path = self.plan(world, goal)
            waypoints[: len(path)] = torch.as_tensor(path, dtype=torch.float32)
            valid[: len(path)] = True
        self.calls += 1
        device = tensordict.device or tensordict.get("action").device
        tensordict.set(ROUTE_KEY, torch.tensor(pushes, device=device))
        tensordict.set("goal", torch.as_tensor(goal, dtype=torch.float32, device=device))
        tensordict.set("waypoints", waypoints.to(device))
        tensordict.set("waypoints_valid", valid.to(device))
        return tensordict

    def plan(self, world: BoxDeliveryWorld, goal: np.ndarray) -> np.ndarray:
        """The path (horizon, 2) from the robot to `goal`: RRT* between their free snaps, exact ends."""
        start = np.asarray(world.robot_pose[:2], dtype=np.float64).copy()
        goal = np.asarray(goal, dtype=np.float64)
        horizon = self.settings.horizon
        if self.straight:  # the authors' code as committed (see the module docstring)
            return np.linspace(start, goal, horizon)
        planner = self._planner_for(world)
        grid = planner.grid
        a = start if grid.free_at(start) else world.planner.nearest_free_world(start)
        b = goal if grid.free_at(goal) else world.planner.nearest_free_world(goal)
        boxes = world.scene.box_centers()
        if self.settings.boxes == "obstacle" and len(boxes):
            reach = self.settings.box_radius + self.settings.robot_radius
            keep = (np.hypot(*(boxes - a).T) > reach) & (np.hypot(*(boxes - b).T) > reach)
            boxes = boxes[keep]
        rng = np.random.default_rng([self.seed, max(self.episode, 0), self.step_in_episode])
        tic = time.perf_counter()
        try:
            result = planner.plan(a, b, rng, boxes, world.layout.receptacle_center)
        except PlanningError:
            self.failed += 1
            return np.linspace(start, goal, horizon)
        finally:
            self.plan_seconds += time.perf_counter() - tic
        self.planned += 1
        self.reached += int(result.reached)
        nodes = result.nodes
        if not np.array_equal(a, start):
            nodes = np.vstack([start, nodes])
        if result.reached and not np.array_equal(b, goal):
            nodes = np.vstack([nodes, goal])
        return resample_path(nodes, horizon)

    def _planner_for(self, world: BoxDeliveryWorld) -> RRTStar:
        if self._planner is None or self._planner_of is not world.planner:  # a new room since the last plan
            self._planner = RRTStar(OccupancyGrid(world.cspaces.free, world.geom), self.settings)
            self._planner_of = world.planner
        return self._planner

    def _count_step(self, tensordict: TensorDictBase) -> None:
        is_init, step_count = tensordict.get("is_init", None), tensordict.get("step_count", None)
        if is_init is not None:
            starts = bool(is_init.reshape(-1)[0])
        elif step_count is not None:
            starts = int(step_count.reshape(-1)[0]) == 0
        else:
            starts = self.episode < 0
        if starts:
            self.episode, self.step_in_episode = self.episode + 1, 0
        else:
            self.step_in_episode += 1


def make_rrt_policy(
    high_level: TensorDictModuleBase | Sequence[TensorDictModuleBase],
    settings: RRTStarSettings | None = None,
    seed: int = 0,
    env: EnvBase | None = None,
    straight: bool = False,
) -> TensorDictSequential:
    """The Q actor (optionally followed by exploration) then the RRT* low level; env low_level='herd'."""
    modules = list(high_level) if isinstance(high_level, Sequence) else [high_level]
    return TensorDictSequential(*modules, RRTLowLevel(settings, seed, env, straight))

"""A fixed scripted pusher: line up behind the box nearest the receptacle, then push it along its path.

Deterministic given the world state, so it serves as the fixed policy of physics-fidelity comparisons
(same task statistics at two physics step sizes) and as a sanity baseline that does deliver boxes.
`ScriptedPusher` plans on a world; `ScriptedPusherPolicy` is the same pusher as a TensorDict module
for an env that executes given paths (`low_level=diffusion`), e.g. with `env.rollout`.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.envs import EnvBase

from herd.envs.specs import MAX_WAYPOINTS
from herd.policies.binding import unwrap_env
from herd.world.actions import goal_to_action
from herd.world.world import BoxDeliveryWorld

STANDOFF = 0.9  # m behind the box centre where a push starts (bumper 0.31 + half box 0.22 + margin)
ALIGN_COS = np.cos(np.radians(25))  # robot->box direction must be this close to the push direction
PUSH_LENGTH = 1.5  # m pushed per decision step at most


class ScriptedPusher:
    """path = policy(world): a waypoint path for `world.step(path=...)`."""

    def __call__(self, world: BoxDeliveryWorld) -> np.ndarray:
        boxes = world.scene.box_centers()
        robot = world.robot_pose[:2]
        planner = world.planner
        dists = np.array([planner.receptacle_distance(b) for b in boxes])
        box = boxes[int(np.argmin(dists))]
        route = planner.path_to_root(planner.receptacle_field, box, world.layout.receptacle_center)
        toward = route[-2] - box  # the route runs receptacle -> box; its last-but-one point leads home
        u = toward / max(np.linalg.norm(toward), 1e-9)
        target = box + u * min(PUSH_LENGTH, np.linalg.norm(toward) + 0.3)
        offset = box - robot
        dist = np.linalg.norm(offset)
        if dist < STANDOFF + 0.4 and offset @ u > ALIGN_COS * dist:
            return planner.shortest_path(robot, target, True)  # lined up: push (around statics if needed)
        # the push start, moved into free space so the robot never aims at a wall (boxes near walls)
        approach = planner.shortest_path(robot, planner.nearest_free_world(box - u * STANDOFF), True)
        return np.vstack([approach, target[None]])  # line up behind the box, then push


class ScriptedPusherPolicy(TensorDictModuleBase):
    """Writes `waypoints` / `waypoints_valid` (the pusher's path) and `action` (the pixel it ends at).

    It plans on the env's own world, so it runs in the process that holds that world: a BoxDeliveryEnv,
    possibly inside TransformedEnvs, not a ParallelEnv (whose worlds live in worker processes). Give the
    env now or bind it later (herd.policies.binding.bind_env; herd.evaluate does, as the `greedy` baseline).
    """

    in_keys = ["robot_pose"]
    out_keys = ["action", "waypoints", "waypoints_valid"]
    binds_to_env = True
    env_low_level = "diffusion"  # it gives paths

    def __init__(self, env: EnvBase | None = None) -> None:
        super().__init__()
        self.world: BoxDeliveryWorld | None = None
        self.pusher = ScriptedPusher()
        if env is not None:
            self.bind(env)

    def bind(self, env: EnvBase) -> ScriptedPusherPolicy:
        base = unwrap_env(env)
        world = getattr(base, "world", None)
        if not isinstance(world, BoxDeliveryWorld):
            raise ValueError(
                f"ScriptedPusherPolicy plans on the env's world, so it needs a BoxDeliveryEnv in this process; "
                f"got {type(base).__name__}"
            )
        if getattr(base, "low_level", None) == "spfa":
            raise ValueError("ScriptedPusherPolicy gives paths: build the env with low_level='diffusion'")
        self.world = world
        return self

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        if tensordict.batch_dims:
            raise ValueError(f"ScriptedPusherPolicy acts on one env (batch_size ()), got {tensordict.batch_size}")
        if self.world is None:
            raise RuntimeError("ScriptedPusherPolicy has no world: give its env, or bind_env(policy, env)")
        path = self.pusher(self.world)
        if len(path) > MAX_WAYPOINTS:  # pruned shortest paths keep corners only; dropping one could cut a wall
            raise ValueError(f"the pusher's path has {len(path)} points, more than the env's {MAX_WAYPOINTS}")
        waypoints = torch.zeros(MAX_WAYPOINTS, 2)
        valid = torch.zeros(MAX_WAYPOINTS, dtype=torch.bool)
        waypoints[: len(path)] = torch.as_tensor(path, dtype=torch.float32)
        valid[: len(path)] = True
        tensordict.set("waypoints", waypoints)
        tensordict.set("waypoints_valid", valid)
        tensordict.set("action", torch.tensor(goal_to_action(path[-1], self.world.action_pose())))
        return tensordict

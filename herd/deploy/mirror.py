"""Poses in, the policies' observation and chosen path out: a simulator env that mirrors the measured scene.

Why a mirror and not a second observation builder: the observation, the box-in-path test and the
feasibility pipeline all read herd's world, so a world placed at the measured poses gives exactly what
the policy sees and does in simulation, by the same code. The mirror never steps its physics; it is
reset once in the measured room (with the boxes first seen) and then moved to each new scene.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase

from herd.deploy.scene import Room, Scene
from herd.envs.box_delivery import BoxDeliveryEnv, _waypoints
from herd.world import controller as ctl
from herd.world.config import ROBOT_RADIUS, WorldConfig
from herd.world.feasibility import feasible_path


@dataclass(frozen=True)
class ChosenPath:
    """The path the simulator would follow for this decision: waypoints, arrival headings, and which low level."""

    points: np.ndarray  # (N, 2) room frame, points[0] the robot's planned start
    headings: np.ndarray  # (N,) heading of the segment arriving at each waypoint (entry 0 unused)
    kind: str  # "shortest" (SAM), "push" (HeRD: the shortest path pushes a box) or "diffusion" (made feasible)
    action: int


class MirrorEnv(BoxDeliveryEnv):
    """A BoxDeliveryEnv whose world is placed at measured poses (`sync`) instead of stepped."""

    def __init__(self, room: Room, config: WorldConfig, low_level: str = "spfa") -> None:
        super().__init__(config, low_level=low_level)
        self.room = room
        self._ids: list[int] | None = None  # marker id of each box the mirror was reset with, in body order
        self.delivered: set[int] = set()

    def sync(self, scene: Scene) -> dict[str, np.ndarray]:
        """Move the mirror to `scene`; boxes inside the receptacle leave it (and count as delivered)."""
        if scene.robot is None:
            raise ValueError("the scene has no robot pose; the policy cannot act without one")
        world = self.world
        if self._ids is None:
            self._ids = sorted(scene.boxes)
            centers = np.array([scene.boxes[k][:2] for k in self._ids]).reshape(-1, 2)
            world.reset(layout=self.room.layout(scene.robot, centers))
        unknown = sorted(set(scene.boxes) - set(self._ids))
        if unknown:
            raise ValueError(f"boxes {unknown} were not in the first scene; every box must be seen at the start")
        phys = world.scene
        for i in reversed(range(len(phys.boxes))):
            marker = self._ids[phys.box_ids[i]]
            pose = scene.boxes.get(marker)
            if pose is not None and self.room.delivered(pose):
                phys.remove_box(i)
                self.delivered.add(marker)
            elif pose is not None:
                phys.set_box_pose(i, *pose)
        phys.set_robot_pose(*scene.robot)
        self._route = None  # the box-in-path answer belongs to the previous scene
        return world.observe()

    def policy_input(self, obs: dict[str, np.ndarray], first: bool) -> TensorDictBase:
        """The tensordict a policy reads, as herd's env gives it (`is_init` marks the trial's first decision)."""
        data = {k: torch.from_numpy(obs[k]) for k in ("observation", "state", "robot_pose")}
        data["is_init"] = torch.tensor([first])
        return TensorDict(data, batch_size=[])

    def chosen_path(self, td: TensorDictBase) -> ChosenPath:
        """The path `BoxDeliveryEnv.step(td)` would follow, without stepping: the same routing as `_execute`."""
        world = self.world
        action = int(td.get("action").item())
        kind = "shortest" if self.low_level == "spfa" else "diffusion"
        if self.low_level == "herd" and self.shortest_path_pushes(action):
            kind = "push"
        if kind != "diffusion":
            points = world.plan_path(world.goal_from_action(action), start=world.action_pose()[:2])
            heads = ctl.path_headings(points)  # before the fix, as the world steps it
            ctl.fix_last_segment(points, heads, ROBOT_RADIUS)
            return ChosenPath(points, heads, kind, action)
        waypoints = _waypoints(td)
        if waypoints is None:
            raise ValueError(f"low_level={self.low_level!r} needs the policy's waypoints; the policy wrote none")
        if world.config.feasibility:
            waypoints[0] = world.robot_pose[:2]
            waypoints = feasible_path(world, waypoints).path
        return ChosenPath(waypoints, ctl.path_headings(waypoints), "diffusion", action)

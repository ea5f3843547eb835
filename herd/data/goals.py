"""Goals for demonstrations: the spatial Q policy's (reference §11), or heuristic ones that resemble them.

The reference collected its demonstrations towards goals picked by the trained HeRD high-level policy with
epsilon 0.1: the policy picks a pixel of its robot-centric map and the goal is the last shortest-path
waypoint for it (the pixel's point, clipped to the room); with a checkpoint, herd.policies.goal_source
does that. Without one, goals are drawn to look like a trained policy's: every goal is a pixel of the same
map (so quantised and clipped exactly as a policy's), and the mix is

- `push` (50 %): just beyond a box on its way to the receptacle (0.4 to 1.5 m past its centre along its
  shortest path home), the goal a pushing policy gives most;
- `approach` (30 %): 0.9 to 1.4 m behind a box, opposite its way home, where a push is lined up;
- `free` (20 %): any free point of the map, the repositioning moves a policy makes between pushes.

Boxes nearer the robot are chosen more often (weight exp(-distance / 2 m)), as a policy paying for the
distance driven prefers them. Heuristic goals are reachable: their cell is connected to the robot's in
the configuration space, lies within 0.5 m of free space, and is at least 1 m from the robot (nearer
goals make drives of fewer than 3 points, which the reference's drop rule discards). With probability
`epsilon` a goal is instead a uniform random pixel, unfiltered, as the policy's exploration.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from herd.world.config import LOCAL_MAP_PIXELS, LOCAL_MAP_WIDTH_M, NUM_ACTIONS, PX_PER_M
from herd.world.world import BoxDeliveryWorld

GoalSource = Callable[[BoxDeliveryWorld], np.ndarray]
GOAL_MIX = {"push": 0.5, "approach": 0.3, "free": 0.2}
PUSH_PAST = (0.4, 1.5)  # m beyond a box centre along its way to the receptacle
APPROACH_BEHIND = (0.9, 1.4)  # m behind a box centre
NEAR_BOX_SCALE = 2.0  # m: box choice weight exp(-distance / scale)
MIN_GOAL_DISTANCE = 1.0  # m from the robot
MAX_OFF_FREE = 0.5  # m from the goal to the nearest free cell
ATTEMPTS = 50


def pixel_of(world: BoxDeliveryWorld, point: np.ndarray) -> int | None:
    """The action pixel whose goal is nearest `point`, or None if the point lies outside the map."""
    x, y, th = world.action_pose()
    dx, dy = float(point[0]) - x, float(point[1]) - y
    forward = dx * math.cos(th) + dy * math.sin(th)
    right = dx * math.sin(th) - dy * math.cos(th)
    half = LOCAL_MAP_WIDTH_M / 2
    row, col = round((half - forward) * PX_PER_M), round((right + half) * PX_PER_M)
    if not (0 <= row < LOCAL_MAP_PIXELS and 0 <= col < LOCAL_MAP_PIXELS):
        return None
    return row * LOCAL_MAP_PIXELS + col


class HeuristicGoals:
    """Goals like a trained policy's without one: mostly at boxes, always reachable (module docstring)."""

    def __init__(self, epsilon: float, rng: np.random.Generator) -> None:
        self.epsilon, self.rng = epsilon, rng
        self.kinds = list(GOAL_MIX)
        self.weights = np.array(list(GOAL_MIX.values()))
        self.last_kind: str | None = None

    def __call__(self, world: BoxDeliveryWorld) -> np.ndarray:
        rng = self.rng
        if rng.random() < self.epsilon:
            self.last_kind = "epsilon"
            return world.goal_from_action(int(rng.integers(NUM_ACTIONS)))
        field = world.planner.field_from(world.robot_pose[:2])
        kind = self.kinds[int(rng.choice(len(self.kinds), p=self.weights))]
        for attempt in range(2 * ATTEMPTS):
            # a kind that finds nothing reachable (no box in view) falls back to a free point
            use = kind if attempt < ATTEMPTS else "free"
            point = self._candidate(world, use)
            if point is None:
                continue
            action = pixel_of(world, point)
            if action is None:
                continue
            goal = world.goal_from_action(action)
            if self._reachable(world, field, goal):
                self.last_kind = use
                return goal
        self.last_kind = "fallback"
        return world.robot_pose[:2] + 0.0  # nowhere reachable to go: a goal where the robot stands

    def _candidate(self, world: BoxDeliveryWorld, kind: str) -> np.ndarray | None:
        rng = self.rng
        if kind == "free":
            return world.goal_from_action(int(rng.integers(NUM_ACTIONS)))
        boxes = world.scene.box_centers()
        if len(boxes) == 0:
            return None
        dist = np.hypot(*(boxes - world.robot_pose[:2]).T)
        weights = np.exp(-dist / NEAR_BOX_SCALE)
        box = boxes[int(rng.choice(len(boxes), p=weights / weights.sum()))]
        planner = world.planner
        route = planner.path_to_root(planner.receptacle_field, box, world.layout.receptacle_center)
        home = route[-2] - box  # the route runs receptacle -> box; its last-but-one point leads home
        norm = float(np.hypot(*home))
        if norm < 1e-9:
            return None
        u = home / norm
        if kind == "push":
            return box + u * min(rng.uniform(*PUSH_PAST), norm + 0.3)
        return box - u * rng.uniform(*APPROACH_BEHIND)

    @staticmethod
    def _reachable(world: BoxDeliveryWorld, field: Any, goal: np.ndarray) -> bool:
        planner, geom = world.planner, world.geom
        if np.hypot(*(goal - world.robot_pose[:2])) < MIN_GOAL_DISTANCE:
            return False
        cell = planner.snap_source(goal)
        if np.hypot(*(geom.pixel_to_world(np.array(cell)) + (0.5 / PX_PER_M, -0.5 / PX_PER_M) - goal)) > MAX_OFF_FREE:
            return False
        return cell == tuple(field.source) or field.dist[cell] > 0

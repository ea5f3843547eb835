"""What one evaluation episode did beyond the env's step outputs, read from `env.world` around each step.

run_episodes sums the env's own outputs (boxes, distance, reward); the task-driven metrics need where each
box started, how far it moved and which were delivered, which only the world knows. The diagnostics of
issue 20 ("why HeRD learns slower") are summed here too: each reward term, the steps that barely moved the
robot and the steps whose chosen pixel lay inside the controller's arrival radius.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from tensordict import TensorDictBase

from herd.evaluation.task_metrics import efficiency, effort, success_rate
from herd.world.actions import action_to_goal
from herd.world.config import BOX_SIZE
from herd.world.rewards import TERMS

DIAGNOSTIC_COLUMNS = (*(f"reward_{term}" for term in TERMS), "stall_steps", "near_goal_steps")


class EpisodeTracker:
    """Per-episode bookkeeping of the boxes (start, distance moved, delivered) and the robot's start.

    Build it right after the env's reset; call `before_step(td)` with the policy's output just before
    `env.step` and `after_step(next)` with the step's "next" tensordict; `columns()` gives the episode's
    extra columns: the task-driven metrics, then the diagnostics (DIAGNOSTIC_COLUMNS).

    `stall_steps` counts steps whose chord distance is under the non-movement reward's distance threshold
    (0.05 m: a turn in place or a blocked push); `near_goal_steps` those whose pixel's goal, as
    herd.world.actions.action_to_goal maps it from the pose before the step (clipped to the room), lies
    within the controller's arrival radius (waypoint_moving_threshold, 0.6 m) of the robot: such a step
    arrives by turning. (Training's logs measure the goal before clipping, so they may count fewer.)
    """

    def __init__(self, world: Any) -> None:
        scene = world.scene
        self.world = world
        self.robot_start = np.array(world.robot_pose[:2], dtype=float)
        self.receptacle = np.array(world.layout.receptacle, dtype=float)
        ids = list(scene.box_ids)
        n = max(ids, default=-1) + 1
        self.start = np.zeros((n, 2))
        self.start[ids] = scene.box_centers()
        self.present = np.zeros(n, dtype=bool)
        self.present[ids] = True  # boxes at the start of the episode
        self.moved = np.zeros(n)
        self.delivered = np.zeros(n, dtype=bool)
        self.odometry = 0.0
        self._before: list[tuple[int, Any, np.ndarray]] = []
        config = world.config
        self.stall_distance = float(config.reward.non_movement_dist)
        self.arrival_radius = float(config.controller.waypoint_moving_threshold)
        self.diagnostics = dict.fromkeys(DIAGNOSTIC_COLUMNS, 0.0)
        self.diagnostics["stall_steps"] = self.diagnostics["near_goal_steps"] = 0

    def before_step(self, td: Any) -> None:
        """Remember each remaining box (its body too: a delivered one leaves the scene, its body keeps its
        pose) and whether the chosen pixel's goal is inside the arrival radius."""
        world, scene = self.world, self.world.scene
        self._before = list(zip(scene.box_ids, scene.boxes, scene.box_centers(), strict=True))
        action = td.get("action", None)
        if action is not None:
            pose = np.asarray(world.robot_pose, dtype=float)
            goal = action_to_goal(int(action), pose, world.layout.room_length, world.layout.room_width)
            self.diagnostics["near_goal_steps"] += int(np.hypot(*(goal - pose[:2])) < self.arrival_radius)

    def after_step(self, nxt: TensorDictBase) -> None:
        """Add each box's centroid displacement this step (a delivered box's up to its removal)."""
        remaining = set(self.world.scene.box_ids)
        for box_id, body, before in self._before:
            now = np.array(tuple(body.position), dtype=float)
            self.moved[box_id] += float(np.hypot(*(now - before)))
            if box_id not in remaining:
                self.delivered[box_id] = True
        self._before = []
        self.odometry += float(nxt["odometry"])
        self.diagnostics["stall_steps"] += int(float(nxt["robot_distance"]) < self.stall_distance)
        terms = nxt["reward_terms"]
        for term in TERMS:
            self.diagnostics[f"reward_{term}"] += float(terms[term])

    def columns(self) -> dict[str, float]:
        """success_rate, efficiency (divisor: odometry), effort (l0: odometry), then the diagnostics."""
        ids = np.flatnonzero(self.present)
        delivered = self.delivered[ids]
        areas = np.full(len(ids), BOX_SIZE**2)
        starts = self.start[ids]
        return {
            "success_rate": success_rate(int(delivered.sum()), len(ids)),
            "efficiency": efficiency(self.robot_start, starts[delivered], self.receptacle, self.odometry),
            "effort": effort(starts, delivered, self.moved[ids], areas, self.receptacle, self.odometry),
            **self.diagnostics,
        }

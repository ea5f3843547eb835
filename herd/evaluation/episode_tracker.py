"""What one evaluation episode did beyond the env's step outputs, read from `env.world` around each step.

run_episodes sums the env's own outputs (boxes, distance, reward); the task-driven metrics need where each
box started, how far it moved and which were delivered, which only the world knows.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from tensordict import TensorDictBase

from herd.evaluation.task_metrics import efficiency, effort, success_rate
from herd.world.config import BOX_SIZE


class EpisodeTracker:
    """Per-episode bookkeeping of the boxes (start, distance moved, delivered) and the robot's start.

    Build it right after the env's reset; call `before_step()` just before `env.step` and
    `after_step(next)` with the step's "next" tensordict; `columns()` gives the episode's extra columns.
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

    def before_step(self) -> None:
        """Remember each remaining box (its body too: a delivered one leaves the scene, its body keeps its pose)."""
        scene = self.world.scene
        self._before = list(zip(scene.box_ids, scene.boxes, scene.box_centers(), strict=True))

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

    def columns(self) -> dict[str, float]:
        """success_rate, efficiency (divisor: odometry) and effort (l0: odometry) of the episode so far."""
        ids = np.flatnonzero(self.present)
        delivered = self.delivered[ids]
        areas = np.full(len(ids), BOX_SIZE**2)
        starts = self.start[ids]
        return {
            "success_rate": success_rate(int(delivered.sum()), len(ids)),
            "efficiency": efficiency(self.robot_start, starts[delivered], self.receptacle, self.odometry),
            "effort": effort(starts, delivered, self.moved[ids], areas, self.receptacle, self.odometry),
        }

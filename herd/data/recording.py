"""One recorded drive to a spatial goal: what every demonstrator (scripted or teleoperated) hands to storage.

A drive becomes one demonstration (herd.data.schema) once interpolated; keeping the raw record separate
lets both demonstrators share the storage and the drop rule without knowing the on-disk format.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

RECORD_SPACING = 0.3  # m between recorded points (reference §11: WAYPOINT_MOVING_THRESHOLD / 2)
MIN_POINTS, MAX_POINTS = 3, 32  # reference drop rule: a demonstration keeps 3 <= N <= 32 recorded points


@dataclass
class Drive:
    """The recorded points of one drive; the last point is the goal (reference §11)."""

    positions: np.ndarray  # [N, 2] robot (x, y) at each recorded point, world frame (m)
    states: np.ndarray  # [N, 24] the env's `state` observation at each recorded point
    goal: np.ndarray  # [2] the spatial goal (world frame)
    overhead: np.ndarray | None = None  # [N, 96, 96] uint8 overhead channel 0 at each point, if kept
    reached: bool = True  # the robot ended within reach of the goal
    info: dict[str, Any] = field(default_factory=dict)  # per-drive measurements (collisions, length, ...)

    def __post_init__(self) -> None:
        self.positions = np.asarray(self.positions, dtype=np.float64).reshape(-1, 2)
        self.states = np.asarray(self.states, dtype=np.float32).reshape(len(self.positions), -1)
        self.goal = np.asarray(self.goal, dtype=np.float64).reshape(2)
        if self.states.shape[1] != 24:
            raise ValueError(f"a drive's states must be [N, 24], got {self.states.shape}")
        if self.overhead is not None and self.overhead.shape[0] != len(self.positions):
            raise ValueError(f"overhead has {self.overhead.shape[0]} frames for {len(self.positions)} points")

    @property
    def num_points(self) -> int:
        return len(self.positions)

    def keep(self) -> bool:
        """The reference's drop rule: fewer than 3 or more than 32 recorded points are not kept."""
        return MIN_POINTS <= self.num_points <= MAX_POINTS

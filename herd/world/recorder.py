"""Record the robot during path following or velocity driving, every `spacing` metres of motion.

Demonstrations are the robot's positions recorded each time it has moved 0.3 m (straight line) from the
last recorded point, with the 24-number state at that moment (reference §11). The world calls
`steps_before_due` to pause its compiled loops just where a record can fall due and `observe` after
each pause; pausing never changes the motion (the follower's state carries over), so a step with a
recorder drives the same path as one without.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol

import numpy as np

from herd.world.controller import UNLIMITED

if TYPE_CHECKING:
    from herd.world.physics import PhysicsScene

DEFAULT_SPACING = 0.3  # m: the reference's WAYPOINT_MOVING_THRESHOLD / 2 (herd.data.recording.RECORD_SPACING)


class RecordedWorld(Protocol):
    """What a recorder reads of the world (herd.world.world.BoxDeliveryWorld is one; it imports this module)."""

    scene: PhysicsScene  # its `robot_pose`

    def low_dim_state(self) -> np.ndarray: ...

    def overhead_channel(self) -> np.ndarray: ...


class MotionRecorder:
    """Positions (and the state, optionally the overhead channel) every `spacing` m of robot motion.

    The first spacing is measured from the robot where the recorder first sees it (the start pose is
    not recorded, as in the reference). `on_point(world)` runs after each recorded point.
    """

    def __init__(
        self,
        spacing: float = DEFAULT_SPACING,
        overhead: bool = False,
        on_point: Callable[[RecordedWorld], None] | None = None,
    ) -> None:
        if not (spacing > 0 and math.isfinite(spacing)):
            raise ValueError(f"recorder spacing must be a positive number of metres, got {spacing!r}")
        self.spacing = float(spacing)
        self.keep_overhead = overhead
        self.on_point = on_point
        self.anchor: np.ndarray | None = None  # xy the next spacing is measured from
        self.positions: list[np.ndarray] = []
        self.states: list[np.ndarray] = []
        self.overhead: list[np.ndarray] = []

    def start(self, xy: np.ndarray) -> None:
        """Measure the first spacing from `xy` (a no-op once started: a drive may span several steps)."""
        if self.anchor is None:
            self.anchor = np.array(xy[:2], dtype=np.float64)

    def steps_before_due(self, x: float, y: float, max_move: float) -> int:
        """Physics steps that cannot bring the robot `spacing` from the anchor (at least 1)."""
        if self.anchor is None or max_move <= 0:
            return UNLIMITED
        remaining = self.spacing - math.hypot(x - self.anchor[0], y - self.anchor[1])
        return max(1, int(remaining / max_move))

    def observe(self, world: RecordedWorld) -> bool:
        """Record the robot now if it is `spacing` or more from the anchor; True if it recorded."""
        xy = world.scene.robot_pose[:2]
        self.start(xy)
        if math.hypot(xy[0] - self.anchor[0], xy[1] - self.anchor[1]) < self.spacing:
            return False
        self.record(world)
        return True

    def record(self, world: RecordedWorld) -> None:
        """Append the robot position and state now, whatever the distance (e.g. at the end of a drive)."""
        xy = world.scene.robot_pose[:2].copy()
        self.positions.append(xy)
        self.states.append(world.low_dim_state())
        if self.keep_overhead:
            self.overhead.append(world.overhead_channel())
        self.anchor = xy
        if self.on_point is not None:
            self.on_point(world)

    def __len__(self) -> int:
        return len(self.positions)

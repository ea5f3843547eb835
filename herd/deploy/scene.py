"""What a pose source sees, in metres in the room frame: the static room, and the poses of robot and boxes.

The room frame is the simulator's: origin at the room's centre, x along its length, the receptacle in
the (+x, +y) corner (the diffusion policy reads the room size off the receptacle's outer corner). A pose
is (x, y, theta), theta counter-clockwise from +x. `PoseMemory` turns per-frame sightings into a `Scene`:
a box not seen keeps its last pose and reports its age; a robot not seen has no pose (the loop stops).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from herd.world.config import BOX_SIZE
from herd.world.layout import Layout, sample_layout

_BOX_CORNERS = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=np.float64) * (BOX_SIZE / 2)


def box_polygon(pose: np.ndarray) -> np.ndarray:
    """(4, 2) corners of a box at (x, y, angle), as the simulator's box_vertices computes them."""
    x, y, a = (float(v) for v in pose)
    c, s = math.cos(a), math.sin(a)
    return _BOX_CORNERS @ np.array([[c, s], [-s, c]]) + (x, y)


def check_pose(name: str, pose: object) -> np.ndarray:
    """A float64 (3,) copy of a finite (x, y, theta), or one ValueError naming the pose."""
    arr = np.asarray(pose, dtype=np.float64)
    if arr.shape != (3,) or not np.isfinite(arr).all():
        raise ValueError(f"{name} must be 3 finite numbers (x, y, theta), got {pose!r}")
    return arr.copy()


@dataclass(frozen=True)
class Room:
    """The static part of the scene, measured once: a herd layout's statics with no robot or boxes in it."""

    template: Layout  # statics, receptacle and size; its robot start and boxes are replaced per scene

    @classmethod
    def named(cls, name: str) -> Room:
        """The statics of a herd layout whose obstacles do not depend on the seed (small_empty, apartment, ...)."""
        first, second = sample_layout(name, np.random.RandomState(0)), sample_layout(name, np.random.RandomState(1))
        same = len(first.static_polygons) == len(second.static_polygons) and all(
            np.array_equal(a, b) for a, b in zip(first.static_polygons, second.static_polygons, strict=True)
        )
        if not same:
            raise ValueError(
                f"layout {name!r} draws its obstacles per room; describe the measured room with Room.from_layout"
            )
        return cls(first)

    @classmethod
    def from_layout(cls, layout: Layout) -> Room:
        return cls(layout)

    @property
    def length(self) -> float:
        return float(self.template.room_length)

    @property
    def width(self) -> float:
        return float(self.template.room_width)

    @property
    def receptacle(self) -> np.ndarray:
        return np.asarray(self.template.receptacle, dtype=np.float64)

    def layout(self, robot: np.ndarray, boxes: np.ndarray) -> Layout:
        """The room with the robot at `robot` (x, y, theta) and boxes centred at `boxes` (n, 2)."""
        boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 2)
        return dataclasses.replace(
            self.template,
            robot_start=check_pose("robot", robot),
            box_centers=boxes.copy(),
            box_headings=np.zeros(len(boxes)),
            num_boxes=len(boxes),
        )

    def inside(self, xy: np.ndarray, margin: float = 0.0) -> bool:
        """Whether the point lies within the room's walls, grown by `margin` metres."""
        x, y = (float(v) for v in xy)
        return abs(x) <= self.length / 2 + margin and abs(y) <= self.width / 2 + margin

    def delivered(self, pose: np.ndarray) -> bool:
        """The simulator's rule: a box is delivered when its four corners lie strictly inside the receptacle."""
        verts = box_polygon(pose)
        lo, hi = self.receptacle.min(axis=0), self.receptacle.max(axis=0)
        return bool(np.all((verts > lo) & (verts < hi)))


@dataclass
class Scene:
    """Poses at one time (s): the robot's (None if not seen) and each box's by marker id, with their ages (s)."""

    time: float
    robot: np.ndarray | None
    boxes: dict[int, np.ndarray] = field(default_factory=dict)
    robot_age: float = 0.0
    box_ages: dict[int, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not math.isfinite(self.time):
            raise ValueError(f"scene time must be finite, got {self.time!r}")
        if self.robot is not None:
            self.robot = check_pose("robot", self.robot)
        self.boxes = {int(k): check_pose(f"box {k}", v) for k, v in self.boxes.items()}
        self.box_ages = {k: float(self.box_ages.get(k, 0.0)) for k in self.boxes}


class PoseMemory:
    """Per-frame sightings -> Scene: unseen boxes keep their last pose (with its age), an unseen robot has none."""

    def __init__(self) -> None:
        self._boxes: dict[int, tuple[np.ndarray, float]] = {}  # id -> (pose, time seen)
        self._robot: tuple[np.ndarray, float] | None = None

    def update(self, time: float, robot: np.ndarray | None, boxes: Mapping[int, np.ndarray]) -> Scene:
        """Record what one frame captured at `time` saw; returns the scene as the memory knows it now."""
        for k, pose in boxes.items():
            self._boxes[int(k)] = (check_pose(f"box {k}", pose), float(time))
        if robot is not None:
            self._robot = (check_pose("robot", robot), float(time))
        seen_robot = robot is not None
        return Scene(
            time=float(time),
            robot=self._robot[0] if seen_robot else None,
            boxes={k: p for k, (p, _) in self._boxes.items()},
            robot_age=0.0 if seen_robot else (math.inf if self._robot is None else time - self._robot[1]),
            box_ages={k: float(time) - t for k, (_, t) in self._boxes.items()},
        )

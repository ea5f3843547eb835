"""The lab's robot: poses from herd's own overhead camera pipeline, velocities over ROS (or poses over ROS too).

`CameraPoses` grabs frames (any `read() -> (ok, frame)` source, e.g. cv2.VideoCapture), locates the
markers and remembers unseen boxes; `LabRobot` pairs it with a RosRobot that only sends velocities.
`load_markers` reads the marker layout from a YAML file:

    corners: {0: [-5.3, 2.8], 1: [5.3, -2.8], 2: [-5.3, -2.8], 3: [5.3, 2.8]}   # tag id: floor centre (m)
    robot: 10
    boxes: {20: 0, 21: 1}                                                        # tag id: box id
    corner_size: 0.3
    object_size: 0.36
    box_height: 0.44
    robot_height: 0.3
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Protocol

import yaml

from herd.deploy.camera import MarkerMap, OverheadCamera
from herd.deploy.robot import WallClock
from herd.deploy.scene import PoseMemory, Scene


class FrameSource(Protocol):
    def read(self) -> tuple[bool, Any]: ...


def load_markers(path: str | Path) -> MarkerMap:
    """The MarkerMap of a YAML file (see the module docstring); one ValueError names a missing key."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no marker layout file at {path}")
    data = yaml.safe_load(path.read_text()) or {}
    missing = [k for k in ("corners", "robot", "boxes") if k not in data]
    if missing:
        raise ValueError(f"{path}: the marker layout needs {missing}")
    sizes = {k: float(data[k]) for k in ("corner_size", "object_size", "box_height", "robot_height") if k in data}
    corners = {int(k): (float(v[0]), float(v[1])) for k, v in data["corners"].items()}
    boxes = {int(k): int(v) for k, v in data["boxes"].items()}
    return MarkerMap(corners, int(data["robot"]), boxes, **sizes)


class CameraPoses:
    """`read(now) -> Scene` from the newest frame; a frame that cannot be read leaves every pose to age."""

    def __init__(self, frames: FrameSource, camera: OverheadCamera) -> None:
        self.frames, self.camera, self.memory = frames, camera, PoseMemory()

    def read(self, now: float) -> Scene:
        ok, frame = self.frames.read()
        robot, boxes = self.camera.locate(frame) if ok else (None, {})
        return self.memory.update(now, robot, boxes)


class LabRobot:
    """The Robot interface: poses from `poses` (CameraPoses), velocities through `drive` (a RosRobot)."""

    def __init__(self, poses: CameraPoses, drive: Any) -> None:
        self.poses, self.drive, self.clock = poses, drive, WallClock()

    def read_poses(self) -> Scene:
        return self.poses.read(self.clock.now())

    def send_velocity(self, linear: float, angular: float) -> None:
        self.drive.send_velocity(linear, angular)

    def stop(self) -> None:
        self.drive.stop()

    def now(self) -> float:
        return self.clock.now()

    def wait(self, seconds: float) -> None:
        self.clock.wait(seconds)

"""The robot interface the deployment loop drives: read poses, send a velocity, stop, and the robot's clock.

Implement these five methods for any stack: herd's simulator is one (herd.deploy.sim_robot, the
sim-to-real harness), ROS over rosbridge another (herd.deploy.ros). `wait` is where time passes: a real
robot sleeps until the next control tick, the simulator integrates the last command for that long.
"""

from __future__ import annotations

import time as _time
from typing import Protocol, runtime_checkable

from herd.deploy.scene import Scene


@runtime_checkable
class Robot(Protocol):
    def read_poses(self) -> Scene:
        """The latest poses, with their capture time and ages (s) on this robot's clock."""
        ...

    def send_velocity(self, linear: float, angular: float) -> None:
        """Command (m/s along the heading, rad/s counter-clockwise) until the next command."""
        ...

    def stop(self) -> None:
        """Zero velocity now."""
        ...

    def now(self) -> float:
        """Seconds on the robot's clock (the clock the poses are stamped with)."""
        ...

    def wait(self, seconds: float) -> None:
        """Let `seconds` of robot time pass."""
        ...


class WallClock:
    """now/wait for a real robot: a monotonic clock, and waits that keep a fixed rate (no drift from work done)."""

    def __init__(self) -> None:
        self._next: float | None = None

    def now(self) -> float:
        return _time.monotonic()

    def wait(self, seconds: float) -> None:
        now = _time.monotonic()
        self._next = now + seconds if self._next is None or self._next < now - seconds else self._next + seconds
        _time.sleep(max(0.0, self._next - now))

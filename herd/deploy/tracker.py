"""Closed-loop rotate-then-translate tracking of a chosen path on fresh poses, within a robot's limits.

It follows the simulator's controller (herd/world/controller.py, reference §6.2) decision for decision:
turn in place while the heading is more than `turn_step` off the waypoint's segment (and still changing),
then drive at full speed steering at the target; a waypoint is reached within the moving threshold and
turning threshold; the per-segment target starts from the nearer of its two points. What differs is
what a real loop needs: it runs at `rate_hz` on measured poses, so its steering gain is per control
period (the simulator's 15 /s is for its 500 Hz physics loop and would oscillate at 10 Hz), velocities
are clipped to the robot's limits, and "blocked" is judged from poses (no progress for `stuck_s`). And
a target behind the robot (more than 90 degrees off) is turned to in place, a target the robot stands on
by its arrival heading: at a clipped turn rate the simulator's steering orbits such a point, flipping
between full left and full right, until the path times out. A turn of nearly 180 degrees keeps its
direction, since a pose one tick late flips the sign of the error at +-180 degrees every tick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from herd.world.config import ControllerConfig

BURGER_MAX_LINEAR = 0.22  # TurtleBot3 Burger's published limits: m/s
BURGER_MAX_ANGULAR = 2.84  # rad/s
MIN_TURN_RATE = 0.5  # rad/s: the simulator's "heading still changing" test, 0.001 rad per 0.002 s step
BACKWARD = math.radians(150)  # heading errors beyond this keep the direction of the turn under way
ON_POINT = 0.05  # m: a point this near gives no direction to steer at
REFERENCE_PATH_SECONDS = 20.0  # the simulator's step limit: 10,000 physics steps of 0.002 s


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class TrackerSettings:
    """Rate, limits and thresholds; `from_controller` takes the thresholds of a policy's world config."""

    rate_hz: float = 10.0
    max_linear: float = BURGER_MAX_LINEAR
    max_angular: float = BURGER_MAX_ANGULAR
    heading_gain: float = 0.5  # fraction of the heading error corrected per control period
    turn_step_deg: float = 15.0
    moving_threshold: float = 0.6  # m
    turning_threshold_deg: float = 10.0
    path_timeout_s: float = REFERENCE_PATH_SECONDS * 0.6 / BURGER_MAX_LINEAR  # the sim's limit, at this speed
    stuck_s: float = 3.0  # driving this long without getting stuck_m nearer the waypoint: the path ends (blocked)
    stuck_m: float = 0.02

    def __post_init__(self) -> None:
        for name in ("rate_hz", "max_linear", "max_angular", "path_timeout_s", "stuck_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"tracker {name} must be a positive number, got {value!r}")
        if not 0 < self.heading_gain <= 1:
            raise ValueError(f"tracker heading_gain must lie in (0, 1], got {self.heading_gain!r}")

    @property
    def period(self) -> float:
        return 1.0 / self.rate_hz

    @classmethod
    def from_controller(cls, cfg: ControllerConfig, **overrides: float) -> TrackerSettings:
        """The simulator controller's thresholds; the path timeout scaled from its speed to this robot's."""
        base = cls(**overrides)
        sim_speed = cfg.speed_gain * cfg.target_speed
        fields = {
            "turn_step_deg": cfg.turn_step_deg,
            "moving_threshold": cfg.waypoint_moving_threshold,
            "turning_threshold_deg": cfg.waypoint_turning_threshold_deg,
            "path_timeout_s": cfg.step_limit * 0.002 * sim_speed / base.max_linear,
        }
        return cls(**{**fields, **overrides})


class PathTracker:
    """`command(pose, time)` -> (linear m/s, angular rad/s), or None once the path has ended (`status` says how)."""

    def __init__(self, settings: TrackerSettings, points: np.ndarray, headings: np.ndarray, time: float) -> None:
        points = np.asarray(points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 2 or len(points) < 2 or not np.isfinite(points).all():
            raise ValueError(f"a path needs at least 2 finite (x, y) waypoints, got shape {points.shape}")
        self.s = settings
        self.points, self.headings = points, np.asarray(headings, dtype=np.float64)
        self.k = 1
        self.done_turning, self.hd_prev, self.first = False, math.inf, True
        self.turn_sign = 0.0
        self.start = time
        self.progress = (time, math.inf, 0)  # (time, distance to waypoint k, k) at the last stuck_m of progress
        self.status = "running"  # running | finished | timeout | stuck

    def command(self, pose: np.ndarray, time: float) -> tuple[float, float] | None:
        if self.status != "running":
            return None
        x, y, th = (float(v) for v in pose)
        s = self.s
        if self._arrived(x, y, th):
            if self.k + 1 >= len(self.points):
                self.status = "finished"
                return None
            self.k += 1
            self.done_turning, self.hd_prev, self.first = False, math.inf, True
        if time - self.start >= s.path_timeout_s:
            self.status = "timeout"
            return None
        hd = _wrap(th - self.headings[self.k])
        changing = abs(hd - self.hd_prev) > MIN_TURN_RATE * s.period  # a turn that stopped is blocked: drive
        turning = not self.done_turning and abs(hd) > math.radians(s.turn_step_deg) and changing
        self.done_turning = self.done_turning or not turning
        self.hd_prev = hd
        tx, ty = self.points[self.k]
        if self.first:  # as the simulator: the segment's controller starts from the nearer of its two points
            ax, ay = self.points[self.k - 1]
            near = (ax - x) ** 2 + (ay - y) ** 2
            if ON_POINT**2 < near < (tx - x) ** 2 + (ty - y) ** 2:  # not one it stands on: no direction to it
                tx, ty = ax, ay
        self.first = False
        if (tx - x) ** 2 + (ty - y) ** 2 < ON_POINT**2:  # on the point: no bearing; turn to its heading
            err, turning = _wrap(self.headings[self.k] - th), True
        else:
            err = _wrap(math.atan2(ty - y, tx - x) - th)
            turning = turning or abs(err) > math.pi / 2  # behind: turn in place, not orbit it at full turn rate
        if abs(err) > BACKWARD and self.turn_sign:  # about to turn all the way round: keep the way it turns
            err = math.copysign(abs(err), self.turn_sign)  # (a late pose would flip it at +-pi every tick)
        self.turn_sign = math.copysign(1.0, err) if err else 0.0
        omega = s.heading_gain * err / s.period
        linear = 0.0 if turning else s.max_linear
        if self._stuck(x, y, time, driving=linear > 0):
            self.status = "stuck"
            return None
        return linear, float(np.clip(omega, -s.max_angular, s.max_angular))

    def _arrived(self, x: float, y: float, th: float) -> bool:
        px, py = self.points[self.k]
        dh = _wrap(th - self.headings[self.k])
        near = math.hypot(px - x, py - y) < self.s.moving_threshold
        return near and abs(dh) < math.radians(self.s.turning_threshold_deg)

    def _stuck(self, x: float, y: float, time: float, driving: bool) -> bool:
        """Driving without getting stuck_m nearer the waypoint for stuck_s: blocked (a wall, boxes it cannot push)."""
        dist = math.hypot(self.points[self.k, 0] - x, self.points[self.k, 1] - y)
        since, best, k = self.progress
        if not driving or k != self.k or dist <= best - self.s.stuck_m:
            self.progress = (time, dist, self.k)
            return False
        return time - since >= self.s.stuck_s

"""The path tracker: rotate, then translate, within the Burger's limits, closed loop on the poses it is given."""

import math

import numpy as np
import pytest

from herd.deploy.tracker import BURGER_MAX_ANGULAR, BURGER_MAX_LINEAR, PathTracker, TrackerSettings
from herd.world import controller as ctl
from herd.world.config import ControllerConfig


def drive(tracker: PathTracker, pose: np.ndarray, seconds: float, dt: float):
    """Integrate a unicycle on the tracker's commands; returns the commands and the final pose."""
    commands = []
    t = 0.0
    while t < seconds:
        cmd = tracker.command(pose, t)
        if cmd is None:
            break
        commands.append(cmd)
        v, w = cmd
        pose = pose + np.array([v * math.cos(pose[2]) * dt, v * math.sin(pose[2]) * dt, w * dt])
        t += dt
    return np.array(commands), pose


def test_turns_in_place_first_then_drives_to_the_end_within_the_limits() -> None:
    s = TrackerSettings()
    path = np.array([[0.0, 0.0], [0.0, 2.0], [2.0, 2.0]])
    tracker = PathTracker(s, path, ctl.path_headings(path), 0.0)
    commands, pose = drive(tracker, np.array([0.0, 0.0, 0.0]), 60.0, s.period)
    assert tracker.status == "finished"
    assert np.hypot(*(pose[:2] - path[-1])) < s.moving_threshold
    # 90 degrees off: it turns left in place (tick 0 aims at the start point it stands on, as the simulator does)
    assert np.all(commands[:3, 0] == 0.0) and np.all(commands[1:3, 1] > 0)
    assert np.all(np.abs(commands[:, 0]) <= BURGER_MAX_LINEAR) and np.all(np.abs(commands[:, 1]) <= BURGER_MAX_ANGULAR)
    assert commands[:, 0].max() == BURGER_MAX_LINEAR


def test_a_blocked_robot_ends_its_path_as_stuck_and_a_long_one_times_out() -> None:
    s = TrackerSettings(stuck_s=2.0)
    path = np.array([[0.0, 0.0], [5.0, 0.0]])
    tracker = PathTracker(s, path, ctl.path_headings(path), 0.0)
    t = 0.0
    while tracker.command(np.zeros(3), t) is not None:  # the pose never changes: blocked
        t += s.period
    assert tracker.status == "stuck" and t == pytest.approx(2.0, abs=2 * s.period)
    slow = PathTracker(TrackerSettings(path_timeout_s=1.0), path, ctl.path_headings(path), 0.0)
    assert slow.command(np.zeros(3), 0.5) is not None and slow.command(np.array([0.1, 0, 0]), 1.0) is None
    assert slow.status == "timeout"


def test_settings_follow_the_simulators_controller_and_reject_bad_values() -> None:
    s = TrackerSettings.from_controller(ControllerConfig(waypoint_moving_threshold=0.4), rate_hz=5.0)
    assert s.moving_threshold == 0.4 and s.period == 0.2
    assert s.path_timeout_s == pytest.approx(20.0 * 0.6 / BURGER_MAX_LINEAR)
    with pytest.raises(ValueError, match="rate_hz must be a positive number"):
        TrackerSettings(rate_hz=0.0)
    with pytest.raises(ValueError, match="heading_gain"):
        TrackerSettings(heading_gain=2.0)
    with pytest.raises(ValueError, match="at least 2 finite"):
        PathTracker(TrackerSettings(), np.zeros((1, 2)), np.zeros(1), 0.0)


def test_a_waypoint_left_behind_is_turned_to_in_place_not_orbited() -> None:
    s = TrackerSettings()
    path = np.array([[0.0, 0.0], [0.3, 0.0], [0.2, 0.0]])  # the second segment turns back on the first
    tracker = PathTracker(s, path, ctl.path_headings(path), 0.0)
    tracker.k, tracker.done_turning, tracker.first = 2, True, False
    v, w = tracker.command(np.array([0.45, 0.0, 0.0]), 0.0)  # the target is 0.25 m straight behind
    assert v == 0.0 and abs(w) == BURGER_MAX_ANGULAR
    commands, pose = drive(tracker, np.array([0.45, 0.0, 0.0]), 30.0, s.period)
    assert tracker.status == "finished" and len(commands) < 100


def test_a_half_turn_on_late_poses_keeps_its_direction() -> None:
    s = TrackerSettings()
    path = np.array([[0.0, 0.0], [2 * math.cos(0.82), 2 * math.sin(0.82)]])  # nearly behind the robot
    tracker = PathTracker(s, path, ctl.path_headings(path), 0.0)
    # the tracker sees the pose of one tick before; a left turn is under way that it has not seen yet
    late, pose, t = np.array([0.0, 0.0, -2.37]), np.array([0.0, 0.0, -2.10]), 0.0
    for _ in range(60):
        cmd = tracker.command(late, t)
        if cmd is None or cmd[0] > 0:
            break
        late = pose.copy()
        pose = pose + (0.0, 0.0, cmd[1] * s.period)
        t += s.period
    assert cmd is not None and cmd[0] > 0, "never finished the half turn"
    assert t < 3.0

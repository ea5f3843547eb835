import math

import numpy as np

from herd.world import controller as ctl
from herd.world.config import ControllerConfig

NO_STATICS = np.zeros((0, 4, 2))


def _drive(path, pose, dt=0.002):
    """Follow `path` with the compiled free-motion integrator in an empty world."""
    path = np.asarray(path, dtype=float)
    heads = ctl.path_headings(path)
    p = ctl.controller_params(ControllerConfig(), dt, 0.63, 0.33)
    st = ctl.new_state()
    pose = np.asarray(pose, dtype=float).copy()
    ctl.advance_free(path, heads, st, pose, np.zeros((0, 3)), NO_STATICS, p)
    return st, pose


def test_headings_and_last_segment_fix():
    path = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 0.3]])
    heads = ctl.path_headings(path)
    assert math.isnan(heads[0]) and heads[1] == 0.0 and heads[2] == math.pi / 2
    ctl.fix_last_segment(path, heads, 0.659)
    assert np.allclose(path[1], path[2]) and heads[1] == math.atan2(0.3, 2.0)


def test_rotate_then_translate_reaches_waypoint_within_threshold():
    st, pose = _drive([[0, 0], [3, 0]], [0, 0, math.pi / 2])  # goal 90 degrees to the right
    assert st[ctl.STATUS] == ctl.FINISHED
    assert np.hypot(pose[0] - 3, pose[1]) < 0.6  # arrival radius of the reference
    assert abs(pose[2]) < math.radians(10)
    # chord distance: planned previous waypoint to the actual robot position at arrival
    assert st[ctl.DIST] == np.hypot(pose[0], pose[1])
    assert st[ctl.ODO] >= st[ctl.DIST] - 1e-9


def test_speed_is_0_6_m_per_s():
    st, pose = _drive([[0, 0], [3, 0]], [0, 0, 0])
    # straight ahead: 2.4 m at 0.6 m/s = 4 s = 2000 steps of 2 ms
    assert abs(st[ctl.STEPS] - 2000) <= 2


def test_step_limit_bounds_the_loop():
    # 10 m at 0.6 m/s needs about 8,300 steps of 2 ms; the limit stops it at 3,000 (6 s), 3.6 m along
    path = np.array([[0.0, 0.0], [10.0, 0.0]])
    p = ctl.controller_params(ControllerConfig(step_limit=3000), 0.002, 0.63, 0.33)
    st, pose = ctl.new_state(), np.array([0.0, 0.0, 0.0])
    ctl.advance_free(path, ctl.path_headings(path), st, pose, np.zeros((0, 3)), NO_STATICS, p)
    assert st[ctl.STATUS] == ctl.STEP_LIMIT
    assert st[ctl.STEPS] == 3000 and abs(pose[0] - 3.6) < 0.01
    assert st[ctl.DIST] == 0.0  # reference quirk 9: the unfinished segment adds no distance


def test_free_motion_stops_before_a_box():
    path = np.array([[0.0, 0.0], [4.0, 0.0]])
    p = ctl.controller_params(ControllerConfig(), 0.002, 0.63, 0.33)
    st = ctl.new_state()
    pose = np.array([0.0, 0.0, 0.0])
    n = ctl.advance_free(path, ctl.path_headings(path), st, pose, np.array([[2.0, 0.0, 0.0]]), NO_STATICS, p)
    assert n > 0 and st[ctl.STATUS] == ctl.RUNNING
    # halted while the bumper (x + 0.31, radius 0.02) is still clear of the box face (2 - 0.22 - 0.02)
    assert 0.0 < (2.0 - 0.24) - (pose[0] + 0.33) < 0.1


def test_free_motion_stops_before_a_wall():
    path = np.array([[0.0, 0.0], [4.0, 0.0]])
    wall = np.array([[[3.0, -5], [10, -5], [10, 5], [3.0, 5]]])
    p = ctl.controller_params(ControllerConfig(), 0.002, 0.63, 0.33)
    st, pose = ctl.new_state(), np.array([0.0, 0.0, 0.0])
    ctl.advance_free(path, ctl.path_headings(path), st, pose, np.zeros((0, 3)), wall, p)
    assert st[ctl.STATUS] == ctl.RUNNING and 3.0 - pose[0] > 0.63

"""Rotate-then-translate path follower (reference §6.2), compiled so the per-physics-step cost is tiny.

The follower is a small state machine over a float64 state vector. `command` gives the robot velocity
for one physics step, `finish` scores the step once the robot has moved (by pymunk, or by
`advance_free`, which integrates the kinematic robot itself while it provably touches nothing).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from herd.world.clearance import bounding_discs, robot_box_gap, static_within
from herd.world.config import ControllerConfig

# State vector slots.
K, DONE_TURNING, HD_PREV, FIRST, DIST, ODO, STATUS, STEPS, NEW_DONE, NEW_HD, HIT_ANY = range(11)
STATE_SIZE = 11
# Status codes.
RUNNING, FINISHED, COLLISION_STOP, STEP_LIMIT = 0, 1, 2, 3
REFERENCE_DT = 0.002
STATIC_MARGIN = 0.03  # static rounding radius 0.02 + 1 cm of slack in the free-motion test (m)
CONTACT_MARGIN = 0.05  # both rounding radii (0.02 each) + 1 cm of slack between robot and box (m)


# Slots of the packed follower constants (`controller_params`): numba functions take one float64 array.
(
    P_DT,
    P_TURN_STEP,
    P_MOVE_THRESHOLD,
    P_TURN_THRESHOLD,
    P_STUCK_MOVE,
    P_SPEED,
    P_TURN_GAIN,
    P_CONTROL_DT,
    P_WRAP_HEADING,
    P_STEP_LIMIT,
    P_ROBOT_BOUND,
    P_BOX_BOUND,
    P_PAPER_STOP,
) = range(13)
PAPER_STOP_DISTANCE = 0.05  # paper-era rule: a hit more than this far from the previous waypoint stops (m)


def controller_params(cfg: ControllerConfig, dt: float, robot_bound: float, box_bound: float) -> np.ndarray:
    """Pack the follower constants; thresholds defined per reference physics step scale with dt."""
    scale = dt / REFERENCE_DT
    p = np.zeros(13)
    p[P_DT] = dt
    p[P_TURN_STEP] = math.radians(cfg.turn_step_deg)
    p[P_MOVE_THRESHOLD] = cfg.waypoint_moving_threshold
    p[P_TURN_THRESHOLD] = math.radians(cfg.waypoint_turning_threshold_deg)
    p[P_STUCK_MOVE] = 0.001 * scale  # collision stop: moved less than this in one physics step
    p[P_SPEED] = cfg.speed_gain * cfg.target_speed
    p[P_TURN_GAIN] = cfg.turn_gain
    p[P_CONTROL_DT] = cfg.control_dt
    p[P_WRAP_HEADING] = 1.0 if cfg.wrap_heading_test else 0.0
    p[P_STEP_LIMIT] = max(1, round(cfg.step_limit / scale))
    p[P_ROBOT_BOUND] = robot_bound
    p[P_BOX_BOUND] = box_bound
    p[P_PAPER_STOP] = 1.0 if cfg.stop_rule == "paper" else 0.0
    return p


def new_state() -> np.ndarray:
    st = np.zeros(STATE_SIZE)
    st[K] = 1.0
    st[HD_PREV] = np.inf
    st[FIRST] = 1.0
    return st


def path_headings(path: np.ndarray) -> np.ndarray:
    """Heading of the segment arriving at each waypoint (h0 undefined, reference §6.1 step 6)."""
    d = np.diff(path, axis=0)
    return np.concatenate([[np.nan], np.arctan2(d[:, 1], d[:, 0])])


def fix_last_segment(path: np.ndarray, headings: np.ndarray, robot_radius: float) -> None:
    """Reference §6.1 step 7: a final segment shorter than the robot radius folds w[-2] onto w[-1]."""
    if len(path) > 2 and np.hypot(*(path[-1] - path[-2])) - robot_radius < 0:
        path[-2] = path[-1]
        d = path[-2] - path[-3]
        headings[-2] = math.atan2(d[1], d[0])


@njit(cache=True)
def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


@njit(cache=True)
def command(path, heads, st, x, y, th, p):
    """Velocity for one physics step; the turning flags it implies go to NEW_DONE / NEW_HD."""
    k = int(st[K])
    hd = _wrap(th - heads[k])
    done = st[DONE_TURNING] > 0
    turning = (not done) and abs(hd) > p[P_TURN_STEP] and abs(hd - st[HD_PREV]) > 0.001
    if not turning:
        done = True
    tx, ty = path[k, 0], path[k, 1]
    if st[FIRST] > 0:  # the per-segment controller starts from the nearer of its two points
        ax, ay = path[k - 1, 0], path[k - 1, 1]
        if (ax - x) ** 2 + (ay - y) ** 2 < (tx - x) ** 2 + (ty - y) ** 2:
            tx, ty = ax, ay
    omega = _wrap(math.atan2(ty - y, tx - x) - th) / p[P_CONTROL_DT]
    speed = 0.0 if turning else p[P_SPEED]
    st[NEW_DONE] = 1.0 if done else 0.0
    st[NEW_HD] = hd
    return speed * math.cos(th), speed * math.sin(th), p[P_TURN_GAIN] * omega


@njit(cache=True)
def finish(path, heads, st, x0, y0, x1, y1, th1, hit, p):
    """Commit one physics step: odometry, collision stop, waypoint arrival, step limit."""
    st[DONE_TURNING] = st[NEW_DONE]
    st[HD_PREV] = st[NEW_HD]
    st[STEPS] += 1
    moved = math.hypot(x1 - x0, y1 - y0)
    st[ODO] += moved
    k = int(st[K])
    px, py = path[k - 1, 0], path[k - 1, 1]
    from_prev = math.hypot(px - x1, py - y1)
    stuck = moved < p[P_STUCK_MOVE] and st[DONE_TURNING] > 0
    if hit and (stuck or (p[P_PAPER_STOP] > 0 and from_prev > PAPER_STOP_DISTANCE)):
        st[DIST] += from_prev
        st[STATUS] = COLLISION_STOP
        return COLLISION_STOP
    # reference: the heading is wrapped into [-pi, pi) and the difference is not; the fix wraps the difference
    dh = _wrap(th1 - heads[k]) if p[P_WRAP_HEADING] > 0 else _wrap(th1) - heads[k]
    if math.hypot(path[k, 0] - x1, path[k, 1] - y1) < p[P_MOVE_THRESHOLD] and abs(dh) < p[P_TURN_THRESHOLD]:
        st[DIST] += from_prev
        if k + 1 >= path.shape[0]:
            st[STATUS] = FINISHED
            return FINISHED
        st[K] = k + 1
        st[DONE_TURNING] = 0.0
        st[HD_PREV] = np.inf
        st[FIRST] = 1.0
    else:
        st[FIRST] = 0.0
    if st[STEPS] >= p[P_STEP_LIMIT]:
        st[STATUS] = STEP_LIMIT
        return STEP_LIMIT
    return RUNNING


@njit(cache=True)
def finish_then_command(path, heads, st, x0, y0, x1, y1, th1, hit, p):
    """`finish` one physics step and, if the path goes on, the next step's `command` (one compiled call)."""
    status = finish(path, heads, st, x0, y0, x1, y1, th1, hit, p)
    if status != RUNNING:
        return status, 0.0, 0.0, 0.0
    vx, vy, w = command(path, heads, st, x1, y1, th1, p)
    return status, vx, vy, w


UNLIMITED = 1 << 62  # advance_free's step cap when nothing (no motion recorder) needs the loop to pause


@njit(cache=True)
def advance_free(path, heads, st, pose, boxes, statics, p, hit=False, max_steps=UNLIMITED):
    """Integrate the kinematic robot without pymunk while nothing can touch it this physics step.

    Boxes are quasi-static (damping 0), so a step in which the robot's swept hull stays clear of every box
    and static obstacle changes only the robot pose (bit-identical to pymunk's update) and the solver's
    tiny corrections of boxes resting in contact, which are skipped (experiments/free_motion/).
    `boxes` is (n, 3) x, y, angle; `hit` is the collision flag as the last contact left it (no contact
    call runs in free motion, so it stays as it was, as in the reference). Returns the number of steps
    taken; stops at the first step that needs pymunk or ends the path, or after `max_steps` (a motion
    recorder's stop: it changes where the loop pauses, never the motion).
    """
    dt = p[P_DT]
    discs = bounding_discs(statics)
    n = 0
    while st[STATUS] == RUNNING and n < max_steps:
        x, y, th = pose[0], pose[1], pose[2]
        vx, vy, w = command(path, heads, st, x, y, th, p)
        sweep = (math.hypot(vx, vy) + abs(w) * p[P_ROBOT_BOUND]) * dt
        if static_within(x, y, statics, discs, p[P_ROBOT_BOUND] + sweep + STATIC_MARGIN):
            return n
        reach = p[P_ROBOT_BOUND] + p[P_BOX_BOUND] + sweep + CONTACT_MARGIN
        for b in range(boxes.shape[0]):
            # inside the bounding discs, decide on the exact robot hull and box square
            near = (boxes[b, 0] - x) ** 2 + (boxes[b, 1] - y) ** 2 <= reach * reach
            if near and robot_box_gap(x, y, th, boxes[b, 0], boxes[b, 1], boxes[b, 2]) <= sweep + CONTACT_MARGIN:
                return n
        # the kinematic update pymunk applies: position += velocity * dt, angle += omega * dt
        pose[0] = x + vx * dt
        pose[1] = y + vy * dt
        pose[2] = th + w * dt
        finish(path, heads, st, x, y, pose[0], pose[1], pose[2], hit, p)
        n += 1
    return n

"""Spatial action to world goal (reference §6.1) and the HeRD box-in-path test (reference §9)."""

from __future__ import annotations

import math

import numpy as np
import shapely

from herd.world.config import BOX_SIZE, LOCAL_MAP_PIXELS, LOCAL_MAP_WIDTH_M, NUM_ACTIONS, PX_PER_M


def check_action(action: int) -> int:
    """The action as a Python int, or one ValueError naming the bad value."""
    try:
        a = int(action)
    except (TypeError, ValueError):
        raise ValueError(f"action must be an integer pixel index in 0..{NUM_ACTIONS - 1}, got {action!r}") from None
    if a != action or not 0 <= a < NUM_ACTIONS:
        raise ValueError(f"action must be an integer pixel index in 0..{NUM_ACTIONS - 1}, got {action!r}")
    return a


def action_to_goal(action: int, robot_pose: np.ndarray, room_length: float, room_width: float) -> np.ndarray:
    """World point of a pixel of the robot-centric map, clipped to the room along the ray from the robot."""
    row, col = divmod(check_action(action), LOCAL_MAP_PIXELS)
    half = LOCAL_MAP_WIDTH_M / 2
    right, forward = -half + col / PX_PER_M, half - row / PX_PER_M  # no +0.5 pixel centring (reference)
    dist = math.hypot(right, forward)
    heading = (robot_pose[2] + math.atan2(-right, forward) + math.pi) % (2 * math.pi) - math.pi
    x0, y0 = float(robot_pose[0]), float(robot_pose[1])
    dx, dy = dist * math.cos(heading), dist * math.sin(heading)
    ratio = 1.0
    for start, delta, bound in ((x0, dx, room_length / 2), (y0, dy, room_width / 2)):
        end = start + delta
        if abs(end) > bound:
            ratio = min(ratio, (math.copysign(bound, end) - start) / delta)
    return np.array([x0 + ratio * dx, y0 + ratio * dy])


def pixel_distances() -> np.ndarray:
    """Metres from the robot to each pixel's goal before clipping to the room, indexed by action (9216,).

    The training logs count goals inside the controller's arrival radius with it, as a lookup per step.
    """
    row, col = np.divmod(np.arange(NUM_ACTIONS), LOCAL_MAP_PIXELS)
    half = LOCAL_MAP_WIDTH_M / 2
    return np.hypot(-half + col / PX_PER_M, half - row / PX_PER_M)


def goal_to_action(goal: np.ndarray, robot_pose: np.ndarray) -> int:
    """The pixel of the robot-centric map nearest a world point (inverse of action_to_goal, clipped to the map).

    Policies that choose a path rather than a pixel (scripted ones) still report the pixel they drive to.
    """
    dx, dy = float(goal[0]) - float(robot_pose[0]), float(goal[1]) - float(robot_pose[1])
    c, s = math.cos(float(robot_pose[2])), math.sin(float(robot_pose[2]))
    forward, left = dx * c + dy * s, -dx * s + dy * c
    half = LOCAL_MAP_WIDTH_M / 2
    col = min(max(round((half - left) * PX_PER_M), 0), LOCAL_MAP_PIXELS - 1)
    row = min(max(round((half - forward) * PX_PER_M), 0), LOCAL_MAP_PIXELS - 1)
    return row * LOCAL_MAP_PIXELS + col


def path_pushes_box(path: np.ndarray, box_vertices: np.ndarray) -> bool:
    """True if the path's polyline comes within half a box size of any box (the shortest path pushes)."""
    if len(box_vertices) == 0:
        return False
    line = shapely.LineString(np.asarray(path, dtype=float))
    boxes = shapely.buffer(shapely.polygons(np.asarray(box_vertices, dtype=float)), BOX_SIZE / 2)
    return bool(np.any(shapely.intersects(line, boxes)))

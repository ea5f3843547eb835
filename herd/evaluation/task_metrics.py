"""Bench-Push's task-driven metrics of one episode (Interactive-Gibson style; reference §12), as pure functions.

HeRD's own evaluation reports boxes and distance only; these say how much of the task was done
(`success_rate`), how direct the robot's route was (`efficiency`) and how much of the pushing went
towards the goal (`effort`), so that policies with equal box counts can still be told apart.
"""

from __future__ import annotations

import numpy as np

ROBOT_MASS = 1.0  # m0 of the effort metric (Bench-Push's value)
TASK_COLUMNS = ("success_rate", "efficiency", "effort")  # their episodes.csv columns, in this order


def mst_length(points: np.ndarray) -> float:
    """Total edge length of a Euclidean minimum spanning tree over (n, 2) points (Prim's, O(n^2)).

    Why: the efficiency metric's shortest tour proxy; n is at most 1 + 2 x boxes, so O(n^2) is nothing.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    n = len(pts)
    if n < 2:
        return 0.0
    in_tree = np.zeros(n, dtype=bool)
    in_tree[0] = True
    best = np.hypot(*(pts - pts[0]).T)  # distance from each point to the tree so far
    total = 0.0
    for _ in range(n - 1):
        candidates = np.where(in_tree, np.inf, best)
        j = int(np.argmin(candidates))
        total += float(candidates[j])
        in_tree[j] = True
        best = np.minimum(best, np.hypot(*(pts - pts[j]).T))
    return total


def nearest_polygon_point(point: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """The point of a closed simple polygon (k, 2) nearest `point`: the point itself when it lies inside.

    Why: "distance to the goal" of Bench-Push's metrics is to the nearest receptacle point, not its centre.
    """
    p = np.asarray(point, dtype=float)
    poly = np.asarray(polygon, dtype=float)
    if _inside(p, poly):
        return p.copy()
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0.0, 1.0)
    feet = a + t[:, None] * ab
    return feet[int(np.argmin(np.hypot(*(feet - p).T)))]


def _inside(p: np.ndarray, poly: np.ndarray) -> bool:
    """Even-odd ray casting; a point on the boundary may fall either way (its nearest point is itself)."""
    x, y = p
    xs, ys = poly[:, 0], poly[:, 1]
    xn, yn = np.roll(xs, -1), np.roll(ys, -1)
    crosses = (ys > y) != (yn > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = xs + (y - ys) * (xn - xs) / (yn - ys)
    return bool(np.count_nonzero(crosses & (x < x_cross)) % 2)


def success_rate(delivered: int, boxes_at_start: int) -> float:
    """Fraction of the episode's boxes delivered (0 for a room without boxes)."""
    return delivered / boxes_at_start if boxes_at_start > 0 else 0.0


def efficiency(robot_start: np.ndarray, delivered_starts: np.ndarray, receptacle: np.ndarray, odometry: float) -> float:
    """MST length over {robot start, each delivered box's start centroid and its nearest receptacle point}
    divided by the robot's distance; 0 when nothing was delivered or the robot did not move.

    The divisor is the odometry (the integrated path length), not the reference's chord sum `distance`:
    Bench-Push divides by the length the robot actually travelled.
    """
    starts = np.asarray(delivered_starts, dtype=float).reshape(-1, 2)
    if len(starts) == 0 or odometry <= 0:
        return 0.0
    goals = np.array([nearest_polygon_point(s, receptacle) for s in starts])
    points = np.vstack([np.asarray(robot_start, dtype=float)[:2], starts, goals])
    return float(mst_length(points) / odometry)


def effort(
    start_centroids: np.ndarray,
    delivered: np.ndarray,
    moved: np.ndarray,
    areas: np.ndarray,
    receptacle: np.ndarray,
    odometry: float,
    robot_mass: float = ROBOT_MASS,
) -> float:
    """(m0 l0 + sum over delivered boxes of area x straight distance start -> nearest receptacle point) /
    (m0 l0 + sum over all boxes of area x distance moved), with l0 the robot's odometry; 0 when nothing moved.

    `start_centroids` (n, 2), `delivered` (n,) bool, `moved` (n,) metres each centroid travelled (summed per
    step), `areas` (n,) m^2: the box area stands in for its mass, as in Bench-Push.
    """
    starts = np.asarray(start_centroids, dtype=float).reshape(-1, 2)
    mask = np.asarray(delivered, dtype=bool).reshape(-1)
    moved = np.asarray(moved, dtype=float).reshape(-1)
    areas = np.asarray(areas, dtype=float).reshape(-1)
    if not len(starts) == len(mask) == len(moved) == len(areas):
        raise ValueError(f"one value per box: {len(starts)} centroids, {len(mask)} flags, {len(moved)}, {len(areas)}")
    robot = robot_mass * odometry
    needed = sum(
        float(area) * float(np.hypot(*(nearest_polygon_point(s, receptacle) - s)))
        for s, area in zip(starts[mask], areas[mask], strict=True)
    )
    spent = robot + float(np.sum(areas * moved))
    return float((robot + needed) / spent) if spent > 0 else 0.0

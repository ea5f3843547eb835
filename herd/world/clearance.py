"""Exact gaps between the robot and the scene, compiled: the test that lets free motion skip pymunk."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from herd.world.config import BOX_SIZE, ROBOT_BUMPER_POLY, ROBOT_MAIN_POLY, ROBOT_WHEEL_X, ROBOT_WHEEL_Y


def _convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise hull (monotone chain)."""
    pts = sorted(map(tuple, points))

    def half(seq):
        out: list[tuple[float, float]] = []
        for p in seq:
            while len(out) >= 2:
                (ax, ay), (bx, by) = out[-2], out[-1]
                if (bx - ax) * (p[1] - ay) - (by - ay) * (p[0] - ax) > 0:
                    break
                out.pop()
            out.append(p)
        return out[:-1]

    return np.array(half(pts) + half(reversed(pts)))


_WHEEL_CORNERS = [(sx * x, sy * y) for sx in (1, -1) for sy in (1, -1) for x in ROBOT_WHEEL_X for y in ROBOT_WHEEL_Y]
# Body-frame hull of every robot shape (main body, bumper, wheels), without the 0.02 rounding radius.
ROBOT_HULL = _convex_hull(np.array([*ROBOT_MAIN_POLY, *ROBOT_BUMPER_POLY, *_WHEEL_CORNERS]))
BOX_SQUARE = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float) * (BOX_SIZE / 2)


def pack_polygons(polygons: list[np.ndarray]) -> np.ndarray:
    """Static convex polygons as one (M, 4, 2) array; triangles repeat their last vertex."""
    out = np.zeros((len(polygons), 4, 2))
    for m, poly in enumerate(polygons):
        poly = np.asarray(poly, dtype=float)
        out[m, : len(poly)] = poly
        out[m, len(poly) :] = poly[-1]
    return out


@njit(cache=True)
def _segment_distance(px, py, ax, ay, bx, by):
    ex, ey = bx - ax, by - ay
    length2 = ex * ex + ey * ey
    t = 0.0 if length2 == 0.0 else min(1.0, max(0.0, ((px - ax) * ex + (py - ay) * ey) / length2))
    return math.hypot(ax + t * ex - px, ay + t * ey - py)


@njit(cache=True)
def _inside(px, py, poly):
    """Point in a convex polygon of either orientation (repeated vertices allowed)."""
    sign = 0.0
    n = poly.shape[0]
    for e in range(n):
        ax, ay = poly[e, 0], poly[e, 1]
        bx, by = poly[(e + 1) % n, 0], poly[(e + 1) % n, 1]
        if ax == bx and ay == by:
            continue
        cross = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
        if sign == 0.0:
            sign = 1.0 if cross > 0 else -1.0
        elif cross * sign < 0:
            return False
    return True


@njit(cache=True)
def _crosses(ax, ay, bx, by, cx, cy, dx, dy):
    d1 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    d2 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax)
    d3 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx)
    d4 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx)
    return d1 * d2 < 0 and d3 * d4 < 0


@njit(cache=True)
def polygon_gap(a, b):
    """Distance between two convex polygons, 0 when they overlap."""
    na, nb = a.shape[0], b.shape[0]
    if _inside(a[0, 0], a[0, 1], b) or _inside(b[0, 0], b[0, 1], a):
        return 0.0
    best = np.inf
    for i in range(na):
        ax, ay, bx, by = a[i, 0], a[i, 1], a[(i + 1) % na, 0], a[(i + 1) % na, 1]
        for j in range(nb):
            cx, cy, dx, dy = b[j, 0], b[j, 1], b[(j + 1) % nb, 0], b[(j + 1) % nb, 1]
            if _crosses(ax, ay, bx, by, cx, cy, dx, dy):
                return 0.0
            best = min(best, _segment_distance(cx, cy, ax, ay, bx, by), _segment_distance(ax, ay, cx, cy, dx, dy))
    return best


@njit(cache=True)
def _place(local, x, y, angle):
    c, s = math.cos(angle), math.sin(angle)
    out = np.empty_like(local)
    for k in range(local.shape[0]):
        out[k, 0] = x + c * local[k, 0] - s * local[k, 1]
        out[k, 1] = y + s * local[k, 0] + c * local[k, 1]
    return out


@njit(cache=True)
def robot_box_gap(x, y, th, bx, by, ba):
    """Gap between the robot hull at (x, y, th) and a box at (bx, by, ba), rounding radii excluded."""
    return polygon_gap(_place(ROBOT_HULL, x, y, th), _place(BOX_SQUARE, bx, by, ba))


@njit(cache=True)
def static_distance(x, y, polys):
    """Distance from a point to the nearest static polygon of an (M, 4, 2) pack (0 inside one)."""
    best = np.inf
    for m in range(polys.shape[0]):
        if _inside(x, y, polys[m]):
            return 0.0
        for e in range(4):
            q = (e + 1) % 4
            best = min(best, _segment_distance(x, y, polys[m, e, 0], polys[m, e, 1], polys[m, q, 0], polys[m, q, 1]))
    return best


@njit(cache=True)
def bounding_discs(polys):
    """(M, 3) centre x, y and radius of a disc holding each polygon of an (M, 4, 2) pack."""
    out = np.empty((polys.shape[0], 3))
    for m in range(polys.shape[0]):
        cx = (polys[m, 0, 0] + polys[m, 1, 0] + polys[m, 2, 0] + polys[m, 3, 0]) / 4
        cy = (polys[m, 0, 1] + polys[m, 1, 1] + polys[m, 2, 1] + polys[m, 3, 1]) / 4
        r = 0.0
        for k in range(4):
            r = max(r, math.hypot(polys[m, k, 0] - cx, polys[m, k, 1] - cy))
        out[m, 0], out[m, 1], out[m, 2] = cx, cy, r
    return out


@njit(cache=True)
def static_within(x, y, polys, discs, limit):
    """`static_distance(x, y, polys) <= limit` (limit > 0), skipping polygons whose disc lies beyond limit.

    A skipped polygon is more than 1 micrometre farther than `limit`, far beyond rounding: same answer.
    """
    for m in range(polys.shape[0]):
        reach = limit + discs[m, 2] + 1e-6
        dx, dy = x - discs[m, 0], y - discs[m, 1]
        if dx * dx + dy * dy > reach * reach:
            continue
        if _inside(x, y, polys[m]):
            return True
        for e in range(4):
            q = (e + 1) % 4
            if _segment_distance(x, y, polys[m, e, 0], polys[m, e, 1], polys[m, q, 0], polys[m, q, 1]) <= limit:
                return True
    return False

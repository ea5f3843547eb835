"""Shortest paths on the c-spaces: straight check, SPFA backtrack, simplify, prune (HERD_REFERENCE.md §4)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from skimage.draw import line as sk_line
from skimage.measure import approximate_polygon

from herd.world.grid import MapGeometry, configuration_spaces, static_obstacle_map
from herd.world.planning import Planner, _douglas_peucker, _line_free, path_length

GEOM = MapGeometry.for_room(10.0, 10.0)
# a 0.4 m thick wall across the middle from the bottom wall up to y = 2, and a closed pocket
WALL = np.array([[-0.2, -6.0], [0.2, -6.0], [0.2, 2.0], [-0.2, 2.0]])
POCKET = [  # a closed 2.3 m square of 0.3 m walls: free inside (after dilation) but unreachable
    np.array([[2.5, 2.5], [4.8, 2.5], [4.8, 2.8], [2.5, 2.8]]),
    np.array([[2.5, 4.5], [4.8, 4.5], [4.8, 4.8], [2.5, 4.8]]),
    np.array([[2.5, 2.5], [2.8, 2.5], [2.8, 4.8], [2.5, 4.8]]),
    np.array([[4.5, 2.5], [4.8, 2.5], [4.8, 4.8], [4.5, 4.8]]),
]


@pytest.fixture(scope="module")
def empty() -> Planner:
    return Planner(GEOM, configuration_spaces(static_obstacle_map(GEOM, [])))


@pytest.fixture(scope="module")
def walled() -> Planner:
    return Planner(GEOM, configuration_spaces(static_obstacle_map(GEOM, [WALL, *POCKET])))


def _world_px(p: Planner, xy: np.ndarray) -> np.ndarray:
    """Inverse of pixel_to_world for path vertices that are pixel corners (rounded, not floored)."""
    return np.stack([np.rint(p.geom.rows / 2 - xy[:, 1] * 9.6), np.rint(p.geom.cols / 2 + xy[:, 0] * 9.6)], 1)


def test_line_free_matches_skimage_line():
    rng = np.random.default_rng(0)
    free = rng.random((40, 50)) > 0.04
    for _ in range(3000):
        r0, r1 = rng.integers(0, 40, 2)
        c0, c1 = rng.integers(0, 50, 2)
        rr, cc = sk_line(r0, c0, r1, c1)
        assert _line_free(free, r0, c0, r1, c1) == bool(free[rr, cc].all())


def test_douglas_peucker_matches_skimage():
    rng = np.random.default_rng(1)
    moves = np.array([[1, 0], [0, 1], [1, 1], [-1, 1], [1, -1], [0, -1], [-1, 0]])
    for n in (1, 2, 3, 5, 20, 120):
        for _ in range(40):
            walk = np.cumsum(moves[rng.integers(0, len(moves), n)], axis=0).astype(np.float64)
            keep = _douglas_peucker(walk, 1.0)
            np.testing.assert_array_equal(walk[keep], approximate_polygon(walk, tolerance=1))


def test_snap_and_line_is_free(walled):
    p = walled
    inside_wall = p.geom.world_to_pixel(np.array([0.0, 0.0]))
    assert not p.cspaces.free_thin[tuple(inside_wall)]
    snapped = p.snap(inside_wall)
    assert p.cspaces.free[tuple(snapped)]
    # the wall is 0.4 m thick, dilated by 6 px on each side: the snapped pixel is ~8 px away
    assert 7 <= abs(int(snapped[1]) - int(inside_wall[1])) <= 9 and snapped[0] == inside_wall[0]
    assert p.cspaces.free_thin[tuple(p.snap(inside_wall, thin=True))]
    batch = p.snap(np.array([inside_wall, inside_wall]))
    assert batch.shape == (2, 2)
    with pytest.raises(ValueError, match="outside"):
        p.snap(np.array([232, 0]))
    a = p.geom.world_to_pixel(np.array([-3.0, 0.0]))
    b = p.geom.world_to_pixel(np.array([3.0, 0.0]))
    assert not p.line_is_free(a, b) and not p.line_is_free(a, b, thin=False)
    c = p.geom.world_to_pixel(np.array([-3.0, 4.0]))
    assert p.line_is_free(c, p.geom.world_to_pixel(np.array([1.5, 4.0])))


def test_straight_shortcut(empty, walled):
    src, dst = np.array([-3.0, -3.1]), np.array([3.3, 2.9])
    path = empty.shortest_path(src, dst, check_straight=True)
    np.testing.assert_array_equal(path, [src, dst])
    assert path.dtype == np.float64
    # without the straight check the SPFA path is pruned down to the same two exact points
    np.testing.assert_array_equal(empty.shortest_path(src, dst, check_straight=False), [src, dst])
    blocked = walled.shortest_path(np.array([-3.0, -3.0]), np.array([3.0, -3.0]), check_straight=True)
    assert len(blocked) > 2


def test_path_around_wall(walled):
    p = walled
    src, dst = np.array([-3.0, -3.0]), np.array([3.05, -2.9])
    path = p.shortest_path(src, dst, check_straight=True)
    assert path.dtype == np.float64 and path.shape[1] == 2 and len(path) >= 3
    np.testing.assert_array_equal(path[0], src)
    np.testing.assert_array_equal(path[-1], dst)
    # it passes above the wall top (y = 2 + 0.2 + dilation 0.66)
    assert path[:, 1].max() > 2.5
    px = _world_px(p, path[1:-1]).astype(int)
    pix = np.vstack([p.geom.world_to_pixel(src), px, p.geom.world_to_pixel(dst)])
    for a, b in zip(pix[:-1], pix[1:], strict=True):
        assert p.line_is_free(a, b, thin=False)
    field = p.field_from(src)
    t = p.snap(p.geom.world_to_pixel(dst))
    geodesic = field.dist[tuple(t)] / 9.6
    length = path_length(path)
    assert geodesic > 12.0  # much longer than the 6 m straight line
    assert 0.92 * geodesic < length < geodesic + 0.3
    # reusing the field gives the same path; a field rooted elsewhere is refused
    np.testing.assert_array_equal(p.shortest_path(src, dst, False, field=field), path)
    with pytest.raises(ValueError, match="rooted"):
        p.shortest_path(dst, src, False, field=field)


def test_unreachable_and_degenerate(walled):
    p = walled
    src, inside = np.array([-3.0, 3.0]), np.array([3.65, 3.65])  # the pocket is closed
    assert p.cspaces.free[tuple(p.geom.world_to_pixel(inside))]
    np.testing.assert_array_equal(p.shortest_path(src, inside, check_straight=False), [src, inside])
    same = np.array([-3.0, 3.01])
    np.testing.assert_array_equal(p.shortest_path(src, same, check_straight=False), [src, same])


def test_path_to_root_and_receptacle_distance(walled):
    p = walled
    rec = np.array([4.25, -4.25])
    field = p.set_receptacle(rec)
    assert field.source == tuple(p.snap(p.geom.world_to_pixel(rec)))
    box = np.array([-3.0, -3.0])
    path = p.path_to_root(field, box, rec)
    np.testing.assert_array_equal(path[0], rec)
    np.testing.assert_array_equal(path[-1], box)
    forward = p.shortest_path(box, rec, check_straight=False)
    assert abs(path_length(path) - path_length(forward)) < 0.15  # ties/pruning differ by direction
    d = p.receptacle_distance(box)
    assert d == pytest.approx(path_length(path), abs=1e-12)
    assert p.receptacle_distance(box) == d and len(p._interior_cache) == 1
    # a move inside the same pixel reuses the cached interior; only the exact end moves
    nudged = box + [0.01, 0.0]
    assert p.receptacle_distance(nudged) == pytest.approx(path_length(p.path_to_root(field, nudged, rec)))
    assert len(p._interior_cache) == 1
    moved = np.array([-3.0, 0.0])
    dm = p.receptacle_distance(moved)
    assert dm != d and len(p._interior_cache) == 2
    assert dm == pytest.approx(path_length(p.path_to_root(field, moved, rec)), abs=1e-12)
    near = rec + [-0.5, 0.3]  # straight line: the Euclidean distance
    assert p.receptacle_distance(near) == pytest.approx(math.hypot(0.5, 0.3))
    p.set_receptacle(rec)
    assert len(p._interior_cache) == 0


def test_receptacle_distance_requires_receptacle():
    p = Planner(GEOM, configuration_spaces(static_obstacle_map(GEOM, [])))
    with pytest.raises(ValueError, match="set_receptacle"):
        p.receptacle_distance(np.zeros(2))


def test_nearest_free_world(walled):
    p = walled
    xy = p.nearest_free_world(np.array([0.05, 0.0]))
    ij = p.geom.world_to_pixel(xy)
    assert p.cspaces.free[tuple(ij)]
    assert 0.7 < abs(xy[0]) < 1.0 and abs(xy[1]) < 0.1
    free_xy = np.array([-3.0, 3.0])
    np.testing.assert_array_equal(p.geom.world_to_pixel(p.nearest_free_world(free_xy)), p.geom.world_to_pixel(free_xy))
    many = p.nearest_free_world(np.array([[0.05, 0.0], [-3.0, 3.0]]))
    assert many.shape == (2, 2)


def test_path_length():
    assert path_length(np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 5.0]])) == 6.0
    assert path_length(np.zeros((1, 2))) == 0.0


def _reference_pipeline(p: Planner, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """Steps 2-6 of reference §4 written with skimage, on this planner's field and c-space."""
    s = tuple(p.snap(p.geom.world_to_pixel(src)))
    t = tuple(p.snap(p.geom.world_to_pixel(dst)))
    field = p.field_from(src)
    cols = p.geom.cols
    cur, pts = t[0] * cols + t[1], []
    pts.append((cur // cols, cur % cols))
    while cur != s[0] * cols + s[1] and field.parents[cur] != -1:
        cur = int(field.parents[cur])
        pts.append((cur // cols, cur % cols))
    pts = approximate_polygon(np.array(pts), tolerance=1)
    kept = [pts[0]]
    for i in range(1, len(pts) - 1):
        rr, cc = sk_line(*kept[-1], *pts[i + 1])
        if not p.cspaces.free[rr, cc].all():
            kept.append(pts[i])
    if len(pts) > 1:
        kept.append(pts[-1])
    if len(kept) < 2:
        return np.stack([src, dst])
    path = p.geom.pixel_to_world(np.array(kept))[::-1].copy()
    path[0], path[-1] = src, dst
    return path


def test_pipeline_matches_skimage_reference(walled):
    rng = np.random.default_rng(3)
    free_px = np.argwhere(walled.cspaces.free)
    for _ in range(25):
        a, b = free_px[rng.integers(len(free_px), size=2)]
        src, dst = walled.geom.pixel_to_world(np.array([a, b]) + rng.random((2, 2)))
        np.testing.assert_array_equal(walled.shortest_path(src, dst, False), _reference_pipeline(walled, src, dst))

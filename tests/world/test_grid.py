"""Maps, c-spaces and distance fields against the reference numbers (HERD_REFERENCE.md §4)."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest
from scipy import ndimage
from skimage.morphology import disk as sk_disk

from herd.world.grid import (
    ROBOT_HALF_WIDTH_PX,
    ROBOT_RADIUS_PX,
    SMALL_MAP_PIXELS,
    MapGeometry,
    configuration_spaces,
    disk,
    distance_field,
    rasterize_polygons,
    static_obstacle_map,
)

SQ2 = math.sqrt(2.0)
LARGE = MapGeometry.for_room(10.0, 10.0)
SMALL = MapGeometry.for_room(10.0, 5.0)


def heapq_dijkstra(free: np.ndarray, source: tuple[int, int]) -> np.ndarray:
    """Plain 8-connected Dijkstra; unreachable / blocked -> 0 like the reference SPFA."""
    rows, cols = free.shape
    dist = np.full(free.shape, np.inf)
    dist[source] = 0.0
    heap = [(0.0, source)]
    while heap:
        d, (i, j) = heapq.heappop(heap)
        if d > dist[i, j]:
            continue
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                ni, nj = i + di, j + dj
                if (di or dj) and 0 <= ni < rows and 0 <= nj < cols and free[ni, nj]:
                    nd = d + (SQ2 if di and dj else 1.0)
                    if nd < dist[ni, nj]:
                        dist[ni, nj] = nd
                        heapq.heappush(heap, (nd, (ni, nj)))
    dist[np.isinf(dist)] = 0.0
    return dist


# --- geometry ------------------------------------------------------------------------------------
def test_map_sizes():
    assert (LARGE.rows, LARGE.cols) == (232, 232)
    assert (SMALL.rows, SMALL.cols) == (184, 232)
    assert LARGE.window == (58, 58) and SMALL.window == (34, 58)
    with pytest.raises(ValueError, match="positive"):
        MapGeometry.for_room(0.0, 5.0)


def test_world_to_pixel_formula():
    g = LARGE
    xy = np.array([[0.0, 0.0], [1.0, 1.0], [-0.05, 0.05], [4.9, -4.9], [100.0, -100.0]])
    ij = g.world_to_pixel(xy)
    assert ij.dtype == np.int64
    expected = [
        [116, 116],
        [math.floor(116 - 9.6), math.floor(116 + 9.6)],  # (106, 125)
        [115, 115],  # floor(116 - 0.48), floor(116 - 0.48)
        [math.floor(116 + 4.9 * 9.6), math.floor(116 + 4.9 * 9.6)],
        [231, 231],  # clipped
    ]
    np.testing.assert_array_equal(ij, expected)
    s = SMALL.world_to_pixel(np.array([-100.0, 100.0]))
    np.testing.assert_array_equal(s, [0, 0])
    np.testing.assert_allclose(g.pixel_to_world(np.array([106, 125])), [9 / 9.6, 10 / 9.6])
    np.testing.assert_allclose(SMALL.pixel_to_world(np.array([92, 116])), [0.0, 0.0])
    with pytest.raises(ValueError, match=r"\(\.\.\., 2\)"):
        g.world_to_pixel(np.zeros(3))


@pytest.mark.parametrize("geom", [LARGE, SMALL])
def test_world_pixel_round_trip(geom):
    ii, jj = np.meshgrid(np.arange(geom.rows), np.arange(geom.cols), indexing="ij")
    ij = np.stack([ii, jj], axis=-1)
    # pixel centres map back exactly; corners (pixel_to_world) within the floor's one-pixel rounding
    np.testing.assert_array_equal(geom.world_to_pixel(geom.pixel_to_world(ij + 0.5)), ij)
    assert np.abs(geom.world_to_pixel(geom.pixel_to_world(ij)) - ij).max() <= 1
    xy = np.random.default_rng(0).uniform(-5, 5, size=(1000, 2)) * [1.0, geom.rows / geom.cols]
    back = geom.pixel_to_world(geom.world_to_pixel(xy))
    d = (xy - back) * [1.0, -1.0]  # x lies right of the corner, y below it, by less than a pixel
    assert (d >= -1e-9).all() and (d < 1 / 9.6 + 1e-9).all()


# --- rasterising ---------------------------------------------------------------------------------
def test_rasterize_unit_square_uses_truncation():
    out = np.zeros((232, 232), np.uint8)
    rasterize_polygons(LARGE, [np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)], out)
    rows, cols = np.nonzero(out)
    # cols int(0)+58..int(9.6)+58 = 58..67, rows 116-58..116-67 = 49..58, offset by 58
    assert (rows.min(), rows.max(), cols.min(), cols.max()) == (107, 116, 116, 125)
    assert out.sum() == 100
    out[:] = 0
    rasterize_polygons(LARGE, [np.array([[-1, -1], [0, -1], [0, 0], [-1, 0]], float)], out, value=7)
    rows, cols = np.nonzero(out)
    # int(-9.6) = -9 (truncation, not floor): cols 49..58 +58, rows 116..125 +58
    assert (rows.min(), rows.max(), cols.min(), cols.max()) == (116, 125, 107, 116)
    assert set(np.unique(out)) == {0, 7}


def test_rasterize_overlap_clip_and_dtypes():
    a = np.array([[0, 0], [2, 0], [2, 2], [0, 2]], float)
    b = a + 1.0
    out = np.zeros((232, 232), np.int32)
    rasterize_polygons(LARGE, [a, b], out)
    assert out[LARGE.world_to_pixel(np.array([1.5, 1.5]))[0], LARGE.world_to_pixel(np.array([1.5, 1.5]))[1]]
    single = np.zeros((232, 232), np.uint8)
    rasterize_polygons(LARGE, [a], single)
    rasterize_polygons(LARGE, [b], single)
    np.testing.assert_array_equal(out.astype(np.uint8), single)  # union, not XOR
    huge = np.zeros((184, 232), np.uint8)
    rasterize_polygons(SMALL, [np.array([[-50, -50], [50, -50], [50, 50], [-50, 50]], float)], huge)
    assert huge.sum() == SMALL_MAP_PIXELS**2
    assert huge[34:150, 58:174].all()
    with pytest.raises(ValueError, match="shape"):
        rasterize_polygons(LARGE, [a], np.zeros((10, 10), np.uint8))
    with pytest.raises(ValueError, match="polygon"):
        rasterize_polygons(LARGE, [np.zeros(4)], np.zeros((232, 232), np.uint8))


def test_static_obstacle_map():
    obs = static_obstacle_map(SMALL, [])
    assert obs.dtype == np.uint8 and obs.shape == (184, 232)
    assert obs.sum() == 184 * 232 - 116 * 116
    assert not obs[34:150, 58:174].any()
    wall = np.array([[-0.5, -2.0], [0.5, -2.0], [0.5, 2.0], [-0.5, 2.0]])
    obs = static_obstacle_map(SMALL, [wall])
    assert obs[92, 116] == 1 and obs[92, 140] == 0


# --- configuration spaces ------------------------------------------------------------------------
def test_disk_radii():
    assert (ROBOT_RADIUS_PX, ROBOT_HALF_WIDTH_PX) == (6, 4)
    for r in (1, 4, 6, 9):
        np.testing.assert_array_equal(disk(r), sk_disk(r))
    assert sk_disk(6).sum() == 113 and sk_disk(4).sum() == 49


def test_single_obstacle_dilation_area():
    obs = np.zeros((60, 70), np.uint8)
    obs[30, 31] = 1
    cs = configuration_spaces(obs)
    assert (~cs.free).sum() == sk_disk(6).sum() == 113
    assert (~cs.free_thin).sum() == sk_disk(4).sum() == 49
    assert not cs.free[30, 37] and cs.free[30, 38] and not cs.free[24, 31] and cs.free[23, 31]
    assert cs.clearance.dtype == np.float32
    assert cs.clearance[30, 31] == 0.0
    assert cs.clearance[33, 35] == pytest.approx(5 / 9.6)  # (3, 4) px away


def test_cspaces_match_scipy_on_random_maps():
    rng = np.random.default_rng(1)
    obs = (rng.random((80, 90)) < 0.01).astype(np.uint8)
    obs[:3] = 1  # an obstacle touching the border
    cs = configuration_spaces(obs)
    for fp, free in ((sk_disk(6), cs.free), (sk_disk(4), cs.free_thin)):
        np.testing.assert_array_equal(free, ~ndimage.binary_dilation(obs.astype(bool), structure=fp))
    for free, idx in ((cs.free, cs.nearest_free), (cs.free_thin, cs.nearest_free_thin)):
        assert idx.dtype == np.int32 and idx.shape == (2, 80, 90)
        assert free[idx[0], idx[1]].all()
        fi, fj = np.nonzero(free)
        ii, jj = np.nonzero(free | True)
        snapped = (idx[0][ii, jj] - ii) ** 2 + (idx[1][ii, jj] - jj) ** 2
        best = ((fi[None, :] - ii[:, None]) ** 2 + (fj[None, :] - jj[:, None]) ** 2).min(axis=1)
        np.testing.assert_array_equal(snapped, best)
    ref = ndimage.distance_transform_edt(obs == 0) / 9.6
    np.testing.assert_allclose(cs.clearance, ref, rtol=1e-6)


def test_configuration_spaces_rejects_full_map():
    with pytest.raises(ValueError, match="no free pixel"):
        configuration_spaces(np.ones((30, 30), np.uint8))


# --- distance field ------------------------------------------------------------------------------
def test_distance_field_straight_and_diagonal():
    free = np.ones((8, 8), bool)
    dist, parents = distance_field(free, (1, 1))
    assert dist.dtype == np.float64 and dist.shape == (8, 8)
    assert parents.dtype == np.int32 and parents.shape == (64,)
    assert dist[1, 6] == 5.0 and dist[6, 1] == 5.0
    assert dist[6, 6] == pytest.approx(5 * SQ2, abs=1e-12)
    assert dist[6, 4] == pytest.approx(3 * SQ2 + 2, abs=1e-12)
    assert dist[1, 1] == 0.0 and parents[1 * 8 + 1] == -1
    assert parents[1 * 8 + 2] == 1 * 8 + 1


def test_distance_field_around_wall_blocked_and_unreachable():
    free = np.ones((7, 9), bool)
    free[0:5, 4] = False  # wall from the top, gap in rows 5-6
    free[:, 8] = False  # column 8 blocked
    dist, parents = distance_field(free, (0, 0))
    expected = heapq_dijkstra(free, (0, 0))
    np.testing.assert_allclose(dist, expected, atol=1e-12)
    # (0,0) -> (5,4): 4 diagonals + 1 down; -> (4,5): 1 diagonal; -> (0,5): 4 up
    assert dist[0, 5] == pytest.approx(5 + 5 * SQ2, abs=1e-12)
    assert dist[0, 4] == 0.0 and parents[4] == -1  # obstacle
    assert (dist[:, 8] == 0).all() and (parents.reshape(7, 9)[:, 8] == -1).all()
    isolated = np.ones((5, 5), bool)
    isolated[:, 2] = False
    d2, p2 = distance_field(isolated, (2, 0))
    assert (d2[:, 3:] == 0).all() and (p2.reshape(5, 5)[:, 3:] == -1).all()
    assert d2[2, 1] == 1.0


def _check_parents(free, dist, parents, source):
    rows, cols = free.shape
    reach = dist > 0
    reach[source] = False
    assert (parents.reshape(rows, cols)[~reach] == -1).all()
    ii, jj = np.nonzero(reach)
    p = parents.reshape(rows, cols)[ii, jj]
    pi, pj = p // cols, p % cols
    step = np.abs(pi - ii) + np.abs(pj - jj)
    assert ((np.abs(pi - ii) <= 1) & (np.abs(pj - jj) <= 1) & (step > 0)).all()
    assert free[pi, pj].all()
    np.testing.assert_allclose(dist[pi, pj] + np.where(step == 2, SQ2, 1.0), dist[ii, jj], atol=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_distance_field_matches_heapq_dijkstra(seed):
    rng = np.random.default_rng(seed)
    rows, cols = rng.integers(5, 40, size=2)
    free = rng.random((rows, cols)) > rng.uniform(0.1, 0.45)
    free[0, 0] = True
    source = (0, 0) if seed % 2 else tuple(int(v) for v in np.argwhere(free)[rng.integers(free.sum())])
    dist, parents = distance_field(free, source)
    np.testing.assert_allclose(dist, heapq_dijkstra(free, source), atol=1e-9)
    _check_parents(free, dist, parents, source)


def test_distance_field_open_room():
    cs = configuration_spaces(static_obstacle_map(LARGE, []))
    dist, parents = distance_field(cs.free, (116, 116))
    # free square is rows/cols 64..167 (116-px window minus the 6-px dilation)
    assert cs.free[64:168, 64:168].all() and cs.free.sum() == 104 * 104
    assert dist[64, 64] == pytest.approx(52 * SQ2)
    assert dist[116, 167] == 51.0
    _check_parents(cs.free, dist, parents, (116, 116))


def test_distance_field_errors():
    free = np.ones((4, 4), bool)
    free[1, 1] = False
    with pytest.raises(ValueError, match="not a free cell"):
        distance_field(free, (1, 1))
    with pytest.raises(ValueError, match="outside"):
        distance_field(free, (4, 0))

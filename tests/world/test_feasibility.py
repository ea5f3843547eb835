"""Feasibility pipeline on hand-made maps: projection, 0.3 m pruning, shortest-path repair (reference §10)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from herd.world import BoxDeliveryWorld
from herd.world.feasibility import (
    PRUNE_DISTANCE,
    as_planner,
    blocked_segments,
    feasible_path,
    make_feasible,
    project_waypoints,
    prune_waypoints,
    repair_segments,
    segment_is_free,
)
from herd.world.grid import MapGeometry, configuration_spaces
from herd.world.planning import Planner, path_length

ROOM = (8.0, 6.0)  # metres, x by y, centred on the origin


def _planner(rects=(), hollow=None) -> Planner:
    """A room with walls at its edges, solid rectangles (x0, y0, x1, y1) and optionally one sealed hollow box."""
    geom = MapGeometry.for_room(*ROOM)
    obstacles = np.ones((geom.rows, geom.cols), np.uint8)

    def fill(x0, y0, x1, y1, value):
        (i0, j0), (i1, j1) = geom.world_to_pixel(np.array([[x0, y1], [x1, y0]]))
        obstacles[i0:i1, j0:j1] = value

    fill(-ROOM[0] / 2, -ROOM[1] / 2, ROOM[0] / 2, ROOM[1] / 2, 0)
    for rect in rects:
        fill(*rect, 1)
    if hollow is not None:  # a closed square room: its inside is free but cut off from the rest
        x0, y0, x1, y1, wall = hollow
        fill(x0, y0, x1, y1, 1)
        fill(x0 + wall, y0 + wall, x1 - wall, y1 - wall, 0)
    return Planner(geom, configuration_spaces(obstacles))


COLUMN = (-0.4, -0.4, 0.4, 0.4)


@pytest.fixture(scope="module")
def column_room() -> Planner:
    return _planner([COLUMN])


def _all_free(planner: Planner, path: np.ndarray) -> bool:
    return all(segment_is_free(planner, path[k], path[k + 1]) for k in range(len(path) - 1))


def _in_rect(points: np.ndarray, rect, margin: float = 0.0) -> np.ndarray:
    x0, y0, x1, y1 = rect
    return (
        (points[:, 0] > x0 - margin)
        & (points[:, 0] < x1 + margin)
        & (points[:, 1] > y0 - margin)
        & (points[:, 1] < y1 + margin)
    )


def test_a_free_straight_path_is_only_pruned(column_room):
    raw = np.linspace([-3.0, 2.0], [3.0, 2.0], 32)  # above the column, 1.6 m clear of it
    out = feasible_path(column_room, raw)
    assert (out.projected, out.repaired, out.dropped, out.blocked) == (0, 0, 0, 0)
    assert np.array_equal(out.path, prune_waypoints(raw)[0])
    assert out.pruned == len(raw) - len(out.path) > 0
    assert np.all(np.isin(out.path, raw))  # points kept, never moved


def test_waypoints_through_a_column_end_free_and_keep_both_endpoints(column_room):
    start, goal = np.array([-3.0, 0.1]), np.array([3.0, -0.1])
    raw = np.linspace(start, goal, 32)
    assert not _all_free(column_room, raw)
    out = feasible_path(column_room, raw)
    assert out.projected > 0 and out.blocked == 0
    assert _all_free(column_room, out.path)
    assert np.array_equal(out.path[0], start) and np.array_equal(out.path[-1], goal)
    assert not _in_rect(out.path, COLUMN, margin=0.4).any()  # nothing within the robot's half width
    assert path_length(out.path) > np.hypot(*(goal - start))
    assert np.array_equal(make_feasible(column_room, raw), out.path)


def test_waypoints_outside_the_room_are_brought_back_in(column_room):
    t = np.linspace(0.0, np.pi, 32)
    start, goal = np.array([-3.0, 1.5]), np.array([3.0, 1.5])
    raw = np.stack([3.0 * -np.cos(t), 1.5 + 3.0 * np.sin(t)], axis=1)  # an arc bulging 3 m past the wall at y=3
    raw[0], raw[-1] = start, goal
    out = feasible_path(column_room, raw)
    assert out.projected > 0 and out.blocked == 0 and _all_free(column_room, out.path)
    assert np.abs(out.path[:, 0]).max() < ROOM[0] / 2 and np.abs(out.path[:, 1]).max() < ROOM[1] / 2
    assert np.array_equal(out.path[0], start) and np.array_equal(out.path[-1], goal)


def test_projection_moves_only_unseen_interior_points_to_the_robot_cspace(column_room):
    raw = np.array([[-3.0, 0.0], [-2.0, 0.0], [0.1, 0.05], [1.0, 2.9], [2.0, 0.0], [0.0, 0.2]])
    out, moved = project_waypoints(column_room, raw)
    assert moved == 2
    assert np.array_equal(out[[0, 1, 4, 5]], raw[[0, 1, 4, 5]])  # seen from the previous point; the ends
    geom, free = column_room.geom, column_room.cspaces.free
    for k in (2, 3):  # inside the column; in the wall band
        i, j = geom.world_to_pixel(out[k])
        assert free[i, j], k
        assert np.array_equal(out[k], column_room.nearest_free_world(raw[k]))
    assert out[2][0] ** 2 + out[2][1] ** 2 > 0.4**2  # out of the column


def test_pruning_keeps_the_ends_and_points_0_3_m_apart():
    raw = np.array([[0.0, 0], [0.1, 0], [0.35, 0], [0.5, 0], [0.9, 0], [1.0, 0]])
    out, n = prune_waypoints(raw)
    assert np.array_equal(out, raw[[0, 2, 5]]) and n == 3  # 0.9 is within 0.3 m of the last point
    rng = np.random.default_rng(0)
    for _ in range(20):
        raw = np.cumsum(rng.normal(0.0, 0.2, size=(32, 2)), axis=0)
        out, n = prune_waypoints(raw)
        assert n == 32 - len(out)
        assert np.array_equal(out[0], raw[0]) and np.array_equal(out[-1], raw[-1])
        gaps = np.hypot(*np.diff(out, axis=0).T)
        if len(out) > 2:
            assert gaps.min() >= PRUNE_DISTANCE
            assert np.hypot(*(out[1:-1] - raw[-1]).T).min() >= PRUNE_DISTANCE
    assert np.array_equal(prune_waypoints(raw, min_dist=0.0)[0], raw)


def test_repair_replaces_only_blocked_segments_with_the_shortest_path(column_room):
    a, b, c = np.array([-3.0, 2.0]), np.array([-2.0, 0.0]), np.array([2.0, 0.0])
    out, repaired, dropped = repair_segments(column_room, np.stack([a, b, c]))
    assert (repaired, dropped) == (1, 0)
    assert np.array_equal(out[:2], np.stack([a, b]))  # the free segment stays as it was
    assert np.array_equal(out[1:], column_room.shortest_path(b, c, False))  # the blocked one: p..q exact
    assert len(out) > 3 and _all_free(column_room, out)


def test_repaired_segments_are_free_even_from_points_outside_the_robot_cspace():
    """Ends in the band between the two c-spaces: the shortest path's swapped-in exact ends are checked too."""
    planner = _planner([COLUMN, (1.5, -3.0, 1.8, 0.5)])
    band = np.argwhere(planner.cspaces.free_thin & ~planner.cspaces.free)
    rng = np.random.default_rng(0)
    repaired = 0
    for _ in range(300):
        a, b = planner.geom.pixel_to_world(band[rng.integers(len(band), size=2)] + 0.5)
        out, n, dropped = repair_segments(planner, np.stack([a, b]))
        assert blocked_segments(planner, out) == 0 and dropped == 0
        assert np.array_equal(out[0], a) and np.array_equal(out[-1], b)
        repaired += n
    assert repaired > 100  # most pairs are blocked by the column or the wall stub


def test_an_interior_point_no_path_reaches_is_dropped():
    pocket = (1.0, -2.0, 3.5, 0.5, 0.2)  # a sealed 2.5 m box: free inside, unreachable from outside
    planner = _planner(hollow=pocket)
    start, inside, goal = np.array([-3.0, -2.0]), np.array([2.25, -0.75]), np.array([-1.0, 2.0])
    i, j = planner.geom.world_to_pixel(inside)
    assert planner.cspaces.free[i, j]
    out, repaired, dropped = repair_segments(planner, np.stack([start, inside, goal]))
    assert dropped == 1 and repaired == 0
    assert np.array_equal(out, np.stack([start, goal]))
    assert blocked_segments(planner, out) == 0


def test_a_goal_in_the_wall_band_is_kept_and_only_its_approach_is_reported(column_room):
    start, goal = np.array([-3.0, 0.0]), np.array([3.0, 2.9])  # goal 0.1 m from the wall
    out = feasible_path(column_room, np.linspace(start, goal, 32))
    assert np.array_equal(out.path[-1], goal)
    assert out.blocked == 1 and not segment_is_free(column_room, out.path[-2], out.path[-1])
    assert _all_free(column_room, out.path[:-1])


def test_a_reset_world_is_accepted_and_bad_input_raises():
    world = BoxDeliveryWorld({"layout": "small_columns"})
    with pytest.raises(ValueError, match="reset BoxDeliveryWorld"):
        as_planner(world)
    world.reset(0)
    assert as_planner(world) is world.planner
    start = world.robot_pose[:2]
    assert np.array_equal(make_feasible(world, np.stack([start, start + 0.01]))[0], start)
    for bad, match in (
        (np.zeros((1, 2)), "at least 2"),
        (np.zeros((4, 3)), r"shape \(N, 2\)"),
        (np.array([[0.0, 0.0], [np.nan, 1.0]]), "NaN"),
    ):
        with pytest.raises(ValueError, match=match):
            feasible_path(world, bad)
    with pytest.raises(ValueError, match="min_dist"):
        prune_waypoints(np.zeros((3, 2)), min_dist=-1.0)


def test_the_pipeline_does_not_import_torch():
    code = "import sys, herd.world.feasibility, herd.world.world; assert 'torch' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)

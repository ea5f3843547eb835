import numpy as np
import shapely

from herd.world.clearance import ROBOT_HULL, pack_polygons, polygon_gap, robot_box_gap, static_distance


def test_static_distance_to_convex_polygons():
    square = np.array([[[0, 0], [1, 0], [1, 1], [0, 1]]], dtype=float)
    triangle = pack_polygons([np.array([[3, 0], [4, 0], [3, 1]])])
    assert static_distance(0.5, 0.5, square) == 0.0
    assert static_distance(2.0, 0.5, square) == 1.0
    assert np.isclose(static_distance(2.0, 2.0, square), np.sqrt(2))
    assert static_distance(3.2, 0.2, triangle) == 0.0
    assert np.isclose(static_distance(4.0, 1.0, triangle), np.sqrt(0.5))


def test_polygon_gap_matches_shapely_on_random_pairs():
    rng = np.random.default_rng(0)
    for _ in range(300):
        a = ROBOT_HULL @ np.array([[np.cos(t := rng.uniform(0, 6.3)), np.sin(t)], [-np.sin(t), np.cos(t)]])
        b = np.array([[-0.22, -0.22], [0.22, -0.22], [0.22, 0.22], [-0.22, 0.22]]) + rng.uniform(-1.2, 1.2, 2)
        want = shapely.Polygon(a).distance(shapely.Polygon(b))
        assert np.isclose(polygon_gap(a, b), want, atol=1e-9)


def test_robot_hull_covers_bumper_and_wheels():
    hull = shapely.Polygon(ROBOT_HULL)
    assert hull.contains(shapely.Point(0.30, 0.52)) and hull.contains(shapely.Point(-0.28, 0.34))
    assert np.isclose(ROBOT_HULL[:, 0].max(), 0.31) and np.isclose(ROBOT_HULL[:, 1].max(), 0.53)
    # a box 1 m straight ahead of a robot facing +x: gap = 1 - 0.22 - 0.31
    assert np.isclose(robot_box_gap(0.0, 0.0, 0.0, 1.0, 0.0, 0.0), 1 - 0.22 - 0.31)

"""Layout geometry and seeded placement against the reference numbers (HERD_REFERENCE.md §2)."""

from __future__ import annotations

import math
from itertools import combinations

import numpy as np
import pytest
from shapely.geometry import Polygon, box
from shapely.ops import unary_union

from herd.world.layout import (
    FILLET_LOCAL,
    LAYOUT_NAMES,
    MIXED_LAYOUTS,
    Layout,
    resolve_layout_name,
    sample_layout,
)

EPS = 1e-9
SEEDS = range(60)
FILLET_AREA = Polygon(FILLET_LOCAL).area
EXPECTED = {  # name: (W, boxes, receptacle centre)
    "small_empty": (5.0, 10, (4.25, 1.75)),
    "small_columns": (5.0, 10, (4.25, 1.75)),
    "large_columns": (10.0, 20, (4.25, 4.25)),
    "large_divider": (10.0, 20, (4.25, 4.25)),
    "large_empty": (10.0, 20, (4.25, 4.25)),
    "apartment": (10.0, 20, (4.25, 4.25)),
}


class RecordingRandomState(np.random.RandomState):
    """Records every (method, low, high) draw; optional scripted values override uniform draws by index."""

    def __init__(self, seed: int, script: dict[int, float] | None = None):
        super().__init__(seed)
        self.calls: list[tuple] = []
        self.script = script or {}

    def uniform(self, low=0.0, high=1.0, size=None):
        index = len(self.calls)
        self.calls.append(("uniform", round(float(low), 6), round(float(high), 6)))
        value = super().uniform(low, high, size)
        return self.script.get(index, value)

    def randint(self, low, high=None, size=None, dtype=int):
        self.calls.append(("randint", low, high))
        return super().randint(low, high, size, dtype)


def layouts(name: str, seeds=SEEDS) -> list[Layout]:
    return [sample_layout(name, np.random.RandomState(s)) for s in seeds]


def fillet(triangles: list[np.ndarray]) -> Polygon:
    """The fillet polygon (not convex: the chamfer bends towards the corner) as the union of its fan."""
    return unary_union([Polygon(t) for t in triangles])


def column_centers(layout: Layout) -> np.ndarray:
    return np.array([c.mean(axis=0) for c in layout.columns]).reshape(-1, 2)


@pytest.mark.parametrize("name", LAYOUT_NAMES)
def test_room_receptacle_walls(name):
    width, num_boxes, center = EXPECTED[name]
    lay = sample_layout(name, np.random.RandomState(0))
    assert lay.name == name and lay.room_length == 10.0 and lay.room_width == width
    assert lay.num_boxes == num_boxes and lay.box_centers.shape == (num_boxes, 2)
    assert lay.box_headings.shape == (num_boxes,)
    np.testing.assert_allclose(lay.receptacle_center, center)
    cx, cy = center
    expected_vertices = [
        (cx - 0.75, cy - 0.75),
        (cx - 0.75, cy + 0.75),
        (cx + 0.75, cy + 0.75),
        (cx + 0.75, cy - 0.75),
    ]
    np.testing.assert_allclose(lay.receptacle, expected_vertices)
    h = width / 2
    expected_walls = [(-19, -h, -5, h), (5, -h, 19, h), (-19, -h - 14, 19, -h), (-19, h, 19, h + 14)]
    assert len(lay.walls) == 4
    for wall, bounds in zip(lay.walls, expected_walls, strict=True):
        np.testing.assert_allclose(Polygon(wall).bounds, bounds)
        assert Polygon(wall).is_valid
    n_div = 0 if lay.divider is None else 1
    assert len(lay.static_polygons) == 4 + len(lay.columns) + n_div + len(lay.corners)
    assert not any(p is lay.receptacle for p in lay.static_polygons)


@pytest.mark.parametrize("name", LAYOUT_NAMES)
def test_boxes_spacing_and_clearances(name):
    for lay in layouts(name, range(25)):
        c = lay.box_centers
        L, W = lay.room_length, lay.room_width
        assert np.all(np.abs(c[:, 0]) <= L / 2 - 0.22) and np.all(np.abs(c[:, 1]) <= W / 2 - 0.22)
        assert np.all((lay.box_headings >= 0) & (lay.box_headings < 2 * np.pi))
        d = np.linalg.norm(c[:, None] - c[None], axis=-1)[np.triu_indices(len(c), 1)]
        assert d.min() > 0.62
        assert np.linalg.norm(c - lay.receptacle_center, axis=1).min() > 1.272 - EPS
        for col in column_centers(lay) if lay.name != "apartment" else []:  # furniture: tests/world/test_apartment.py
            assert np.linalg.norm(c - col, axis=1).min() > 0.972 - EPS
        if lay.divider is not None:
            y_div = lay.divider[:, 1].mean()
            assert np.abs(c[:, 1] - y_div).min() > 0.672 - EPS


@pytest.mark.parametrize(
    ("name", "drawn_range", "y_max"),
    [("small_columns", {1, 2}, 0.4), ("large_columns", set(range(1, 8)), 2.9)],
)
def test_columns(name, drawn_range, y_max):
    drawn_counts, final_counts = set(), set()
    for seed in range(300):
        rng = RecordingRandomState(seed)
        lay = sample_layout(name, rng)
        assert rng.calls[3][:2] == ("randint", 1)  # count drawn right after the robot start
        replay = np.random.RandomState(seed)
        replay.uniform(size=3)
        drawn = replay.randint(1, 3 if name == "small_columns" else 8)
        drawn_counts.add(drawn)
        final_counts.add(len(lay.columns))
        assert len(lay.columns) <= drawn
        centers = column_centers(lay)
        for poly, (x, y) in zip(lay.columns, centers, strict=True):
            np.testing.assert_allclose(Polygon(poly).bounds, (x - 0.5, y - 0.5, x + 0.5, y + 0.5))
            assert abs(x) <= 2.9 + EPS and abs(y) <= y_max + EPS
            assert math.dist((x, y), lay.robot_start[:2]) > 1 + 0.65902
            assert math.dist((x, y), lay.receptacle_center) > 1.75
        for a, b in combinations(centers, 2):
            assert math.dist(a, b) > 2.0
    assert drawn_counts == drawn_range
    # Drops (near the robot) and failed retries thin the drawn count, more so in the crowded large room.
    assert min(final_counts) == 0 and max(final_counts) == max(drawn_range)


def test_column_near_robot_dropped_near_column_retried():
    # Seed 0 draws 2 columns. Robot scripted at (0, 0); draws 4,5 are column 1, 6,7 the next try.
    col = ("uniform", -2.9, 2.9)
    box_x = ("uniform", -4.78, 4.78)
    # Column 1 within 1.659 m of the robot: dropped (not retried), so draws 6,7 are already column 2.
    rng = RecordingRandomState(0, {0: 0.0, 1: 0.0, 4: 0.5, 5: 0.0, 6: 2.5, 7: 0.2})
    lay = sample_layout("small_columns", rng)
    assert rng.calls[3] == ("randint", 1, 3) and rng.calls[4] == rng.calls[6] == col and rng.calls[8] == box_x
    np.testing.assert_allclose(column_centers(lay), [(2.5, 0.2)])
    # Column 2 within 2 m of column 1 (but clear of the robot): retried, accepted on its second try.
    rng = RecordingRandomState(0, {0: 0.0, 1: 0.0, 4: -2.5, 5: 0.0, 6: -2.0, 7: 0.4, 8: 2.5, 9: 0.0})
    lay = sample_layout("small_columns", rng)
    assert rng.calls[8] == col and rng.calls[10] == box_x
    np.testing.assert_allclose(column_centers(lay), [(-2.5, 0.0), (2.5, 0.0)])


def test_divider_geometry_and_fillets():
    seen_y = []
    for lay in layouts("large_divider", range(200)):
        assert lay.divider is not None and not lay.columns
        x0, y0, x1, y1 = Polygon(lay.divider).bounds
        assert (x0, x1) == (-3.0, 5.0) and y1 - y0 == pytest.approx(0.5)
        y_div = (y0 + y1) / 2
        assert -1.25 <= y_div <= 1.25
        assert math.dist((1.0, y_div), lay.robot_start[:2]) > 3 * 0.65902
        seen_y.append(y_div)
        assert len(lay.corners) == 15
        div = Polygon(lay.divider)
        below = fillet(lay.corners[9:12])
        above = fillet(lay.corners[12:15])
        assert below.area == pytest.approx(FILLET_AREA) and above.area == pytest.approx(FILLET_AREA)
        assert below.bounds == pytest.approx((4.0, y0 - 1.0, 5.0, y0))
        assert above.bounds == pytest.approx((4.0, y1, 5.0, y1 + 1.0))
        assert below.intersection(div).area < 1e-12 and above.intersection(div).area < 1e-12
    assert min(seen_y) < -1.0 and max(seen_y) > 1.0


def test_divider_resamples_robot_start():
    # Robot start scripted onto the divider line (1, 0): every y in [-1.25, 1.25] is within 1.977 m, so all
    # 100 y draws are rejected, then the robot start is redrawn (3 draws) and the next y is accepted.
    script = {0: 1.0, 1: 0.0, 103: -3.0, 104: -3.0, 106: 0.5}
    rng = RecordingRandomState(0, script)
    lay = sample_layout("large_divider", rng)
    assert rng.calls[3:103] == [("uniform", -1.25, 1.25)] * 100
    assert rng.calls[103:106] == [
        ("uniform", -4.08, 4.08),
        ("uniform", -4.08, 4.08),
        ("uniform", 0.0, 6.283185),
    ]
    assert rng.calls[106] == ("uniform", -1.25, 1.25)
    assert rng.calls[107] == ("uniform", -4.78, 4.78)  # boxes follow
    np.testing.assert_allclose(lay.robot_start[:2], (-3.0, -3.0))
    assert lay.divider[:, 1].mean() == pytest.approx(0.5)


def test_draw_order_columns():
    rng = RecordingRandomState(3)
    lay = sample_layout("small_columns", rng)
    robot = [("uniform", -4.08, 4.08), ("uniform", -1.58, 1.58), ("uniform", 0.0, 6.283185)]
    assert rng.calls[:3] == robot
    assert rng.calls[3] == ("randint", 1, 3)
    box = [("uniform", -4.78, 4.78), ("uniform", -2.28, 2.28), ("uniform", 0.0, 6.283185)]
    rest = rng.calls[4:]
    n_col = next(i for i, c in enumerate(rest) if c == box[0])
    assert n_col % 2 == 0 and n_col >= 2 * len(lay.columns)
    assert rest[:n_col] == [("uniform", -2.9, 2.9), ("uniform", -0.4, 0.4)] * (n_col // 2)
    boxes = rest[n_col:]
    assert len(boxes) % 3 == 0 and boxes == box * (len(boxes) // 3)


def test_stream_replay_small_empty():
    # Independent replay of the reference sampler for an obstacle-free room.
    seed = 11
    lay = sample_layout("small_empty", np.random.RandomState(seed))
    rs = np.random.RandomState(seed)
    start = (rs.uniform(-4.08, 4.08), rs.uniform(-1.58, 1.58), rs.uniform(0, 2 * np.pi))
    np.testing.assert_allclose(lay.robot_start, start, rtol=0, atol=1e-12)
    boxes = []
    while len(boxes) < 10:
        x, y, h = rs.uniform(-4.78, 4.78), rs.uniform(-2.28, 2.28), rs.uniform(0, 2 * np.pi)
        if math.dist((x, y), (4.25, 1.75)) <= 1.272 or any(math.dist((x, y), b[:2]) <= 0.62 for b in boxes):
            continue
        boxes.append((x, y, h))
    np.testing.assert_allclose(lay.box_centers, np.array(boxes)[:, :2], rtol=0, atol=1e-12)
    np.testing.assert_allclose(lay.box_headings, np.array(boxes)[:, 2], rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", LAYOUT_NAMES)
def test_robot_start_ranges(name):
    half_y = EXPECTED[name][0] / 2 - 0.92
    starts = np.array([lay.robot_start for lay in layouts(name, range(100))])
    assert np.all(np.abs(starts[:, 0]) <= 4.08) and np.all(np.abs(starts[:, 1]) <= half_y)
    assert np.all((starts[:, 2] >= 0) & (starts[:, 2] < 2 * np.pi))
    assert starts[:, 0].max() - starts[:, 0].min() > 4.0


@pytest.mark.parametrize("name", [n for n in LAYOUT_NAMES if n != "apartment"])  # it has none: test_apartment.py
def test_fillets_inside_room(name):
    local = [(0, 0), (0, -1), (0.19134, -0.53806), (0.53806, -0.19134), (1, 0)]
    np.testing.assert_allclose(FILLET_LOCAL, local, atol=1e-5)
    lay = sample_layout(name, np.random.RandomState(5))
    L, W = lay.room_length, lay.room_width
    room = box(-L / 2, -W / 2, L / 2, W / 2).buffer(EPS)
    expected_corners = [(-L / 2, W / 2), (L / 2, -W / 2), (-L / 2, -W / 2)]  # TL, BR, BL: not TR (receptacle)
    assert len(lay.corners) == (15 if lay.divider is not None else 9)
    for tri in lay.corners:
        assert tri.shape == (3, 2) and Polygon(tri).area > 0.05 and room.contains(Polygon(tri))
    for k, corner in enumerate(expected_corners):
        tris = lay.corners[3 * k : 3 * k + 3]
        assert all(np.allclose(t[0], corner) for t in tris)  # fanned from the room corner
        hull = fillet(tris)
        assert hull.area == pytest.approx(FILLET_AREA)
        assert hull.distance(Polygon(lay.receptacle)) > 1.0


def test_determinism_and_stream_continuation():
    for name in (*LAYOUT_NAMES, "large_mixed"):
        a = sample_layout(name, np.random.RandomState(7))
        b = sample_layout(name, np.random.RandomState(7))
        assert a.name == b.name
        np.testing.assert_array_equal(a.robot_start, b.robot_start)
        np.testing.assert_array_equal(a.box_centers, b.box_centers)
        np.testing.assert_array_equal(a.box_headings, b.box_headings)
        assert len(a.static_polygons) == len(b.static_polygons)
        for p, q in zip(a.static_polygons, b.static_polygons, strict=True):
            np.testing.assert_array_equal(p, q)
        rng = np.random.RandomState(7)
        first, second = sample_layout(name, rng), sample_layout(name, rng)
        np.testing.assert_array_equal(first.box_centers, a.box_centers)
        assert not np.allclose(first.robot_start, second.robot_start)
        rng2 = np.random.RandomState(7)
        again = [sample_layout(name, rng2) for _ in range(2)]
        np.testing.assert_array_equal(again[1].box_centers, second.box_centers)
        np.testing.assert_array_equal(again[1].robot_start, second.robot_start)


def test_mixed_layout():
    assert MIXED_LAYOUTS["large_mixed"] == MIXED_LAYOUTS["small_mixed"] == ("large_columns", "large_divider")
    names = set()
    for lay in layouts("large_mixed", range(40)):
        names.add(lay.name)
        assert lay.room_width == 10.0 and lay.num_boxes == 20 and lay.box_centers.shape == (20, 2)
        assert (lay.divider is not None) == (lay.name == "large_divider")
    assert names == {"large_columns", "large_divider"}
    # The member is the first draw of the stream: randint(2).
    for seed in range(10):
        member = MIXED_LAYOUTS["large_mixed"][np.random.RandomState(seed).randint(2)]
        assert resolve_layout_name("large_mixed", np.random.RandomState(seed)) == member


def test_resolve_concrete_name_draws_nothing():
    rng = np.random.RandomState(1)
    before = rng.get_state()[1].copy(), rng.get_state()[2]
    for name in LAYOUT_NAMES:
        assert resolve_layout_name(name, rng) == name
    after = rng.get_state()
    np.testing.assert_array_equal(after[1], before[0])
    assert after[2] == before[1]


@pytest.mark.parametrize("bad", ["medium_columns", "large_mixed_x", ""])
def test_unknown_layout_raises(bad):
    with pytest.raises(ValueError, match="unknown layout") as err:
        sample_layout(bad, np.random.RandomState(0))
    assert repr(bad) in str(err.value) and "small_empty" in str(err.value) and "large_mixed" in str(err.value)
    with pytest.raises(ValueError, match="unknown layout"):
        resolve_layout_name(bad, np.random.RandomState(0))


def test_bad_rng_raises():
    with pytest.raises(ValueError, match="RandomState"):
        sample_layout("small_empty", np.random.default_rng(0))


def test_small_mixed_draws_the_large_obstacle_rules_in_the_small_room():
    drawn = [sample_layout("small_mixed", np.random.RandomState(seed)) for seed in range(40)]
    assert {layout.name for layout in drawn} == {"large_columns", "large_divider"}
    assert all(layout.room_width == 5.0 and layout.num_boxes == 10 for layout in drawn)
    assert any(layout.divider is not None for layout in drawn)
    # the large rooms keep their own size and box count
    large = sample_layout("large_mixed", np.random.RandomState(0))
    assert large.room_width == 10.0 and large.num_boxes == 20

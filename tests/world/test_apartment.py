"""The apartment layout (HERD_REFERENCE.md §18): fixed furniture, no fillets, robot and boxes clear of it."""

import numpy as np
from shapely.geometry import Point, Polygon

from herd.world import BoxDeliveryWorld
from herd.world.config import ROBOT_RADIUS
from herd.world.layout import APARTMENT_FURNITURE, sample_layout


def test_furniture_is_fixed_and_everything_is_drawn_clear_of_it() -> None:
    rects = [
        Polygon([(x - l / 2, y - w / 2), (x + l / 2, y - w / 2), (x + l / 2, y + w / 2), (x - l / 2, y + w / 2)])
        for x, y, l, w in APARTMENT_FURNITURE
    ]
    for seed in range(20):
        lay = sample_layout("apartment", np.random.RandomState(seed))
        assert (lay.room_length, lay.room_width, lay.num_boxes) == (10.0, 10.0, 20)
        assert lay.corners == [] and lay.divider is None and len(lay.columns) == 7
        for col, rect in zip(lay.columns, rects, strict=True):
            assert Polygon(col).equals(rect)
        assert min(r.distance(Point(lay.robot_start[:2])) for r in rects) > ROBOT_RADIUS
        for c in lay.box_centers:
            assert min(r.distance(Point(c)) for r in rects) > 0.372 - 1e-9


def test_the_world_runs_in_it() -> None:
    world = BoxDeliveryWorld({"layout": "apartment"}, seed=0)
    obs = world.reset()
    assert obs["observation"].shape == (4, 96, 96)
    res = world.step(action=int(np.random.default_rng(0).integers(9216)))
    assert np.isfinite(res.reward) and res.boxes_total >= 0

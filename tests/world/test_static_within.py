"""clearance.static_within (the free-motion test, with disc culling) answers as static_distance <= limit."""

import numpy as np

from herd.world.clearance import bounding_discs, pack_polygons, static_distance, static_within
from herd.world.layout import sample_layout


def test_static_within_matches_static_distance_even_at_the_limit():
    polys = pack_polygons(sample_layout("large_columns", np.random.RandomState(0)).static_polygons)
    discs = bounding_discs(polys)
    rng = np.random.default_rng(0)
    for x, y in rng.uniform([-10.0, -10.0], [10.0, 10.0], size=(3000, 2)):
        d = static_distance(x, y, polys)
        for limit in (0.35, 0.5, 1.0, max(d, 1e-3), np.nextafter(max(d, 1e-3), 0.0)):
            assert static_within(x, y, polys, discs, limit) == (d <= limit)

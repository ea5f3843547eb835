"""The paired demonstrator bench: both demonstrators drive from the same snapshot to the same goal."""

import numpy as np

from herd.bench.demonstrator_pairs import box_moves, markdown, run, summarise
from herd.world.world import BoxDeliveryWorld


def test_a_demonstrator_paired_with_itself_drives_the_same() -> None:
    rows = run(("avoid", "avoid"), demos=3, per_room=3, seed=0, checkpoint=None, epsilon=0.0)
    assert len(rows) == 3
    a, b = summarise(rows, "a"), summarise(rows, "b")
    assert a == b  # bit-identical restores: the same drives
    text = markdown(("avoid", "avoid"), rows, "cmd")
    assert "box progress per metre driven" in text and "box progress +0.00 ± 0.00 m" in text


def test_box_moves_counts_a_delivered_box_whole_and_a_pushed_back_box_negative() -> None:
    world = BoxDeliveryWorld({"layout": "large_empty"}, seed=0)
    world.reset()
    ids = list(world.scene.box_ids)
    distances = np.array([world.planner.receptacle_distance(c) for c in world.scene.box_centers()])
    world.scene.remove_box(0)  # as a delivery does
    world.scene.set_box_pose(0, -4.0, -4.0, 0.0)  # the box now first: far from the receptacle
    moves = box_moves(world, ids, distances)
    assert moves[0] == distances[0]
    assert moves[1] < 0 and np.allclose(moves[2:], 0.0)

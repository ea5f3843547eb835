"""The stuck-box test asks what the reference asks: does a vertex of the box lie inside a static obstacle?"""

import math

import numpy as np
import pytest

from herd.world import BoxDeliveryWorld
from herd.world.layout import DIVIDER_LENGTH, DIVIDER_WIDTH, FILLET_LOCAL
from herd.world.physics import BOX_HALF

DEPTH = 0.05  # how far a box vertex is pushed into (or kept out of) the obstacle


def _world(layout: str, seed: int) -> BoxDeliveryWorld:
    world = BoxDeliveryWorld({"layout": layout}, seed=seed)
    world.reset()
    return world


def _wall(world, depth):
    return np.array([world.layout.room_length / 2 - BOX_HALF + depth, 0.0])


def _column(world, depth):
    cx, cy = world.layout.columns[0].mean(axis=0)
    return np.array([cx - 0.5 - BOX_HALF + depth, cy])


def _divider(world, depth):
    lo = world.layout.divider[:, 1].min()
    assert math.isclose(world.layout.divider[:, 1].max() - lo, DIVIDER_WIDTH)
    return np.array([world.layout.room_length / 2 - DIVIDER_LENGTH / 2, lo - BOX_HALF + depth])


def _fillet(world, depth):
    """Bottom-left corner: the fillet's chamfer crosses the diagonal midway between its 2nd and 3rd points."""
    rot = np.array([[0.0, -1.0], [1.0, 0.0]])  # that corner's fillet is the local one turned by +90 deg
    crossing = (FILLET_LOCAL[2] + FILLET_LOCAL[3]) @ rot.T / 2
    corner = -np.array([world.layout.room_length, world.layout.room_width]) / 2
    vertex = corner + crossing - depth * np.array([1.0, 1.0]) / math.sqrt(2)
    return vertex + BOX_HALF


CASES = {
    "wall": ("small_empty", 0, _wall),
    "column": ("small_columns", 0, _column),
    "divider": ("large_divider", 0, _divider),
    "fillet": ("small_empty", 0, _fillet),
}


@pytest.mark.parametrize("kind", CASES)
def test_a_box_pushed_5cm_into_a_static_is_inside_and_one_5cm_short_is_not(kind):
    layout, seed, place = CASES[kind]
    world = _world(layout, seed)
    world.scene.teleport_box(0, place(world, DEPTH))
    assert world.scene.box_in_static(0)
    world.scene.teleport_box(0, place(world, -DEPTH))
    assert not world.scene.box_in_static(0)


def test_boxes_on_open_floor_and_boxes_touching_the_robot_are_not_inside_a_static():
    world = _world("small_empty", 0)
    assert not any(world.scene.box_in_static(i) for i in range(len(world.scene.boxes)))
    x, y, _ = world.robot_pose
    world.scene.teleport_box(0, np.array([x, y]))  # overlapping the robot, far from every static
    assert not world.scene.box_in_static(0)


def test_settling_leaves_a_box_beside_a_wall_where_it_is():
    """Under the old check every box within about half a metre of a static was moved after each push."""
    world = _world("small_empty", 0)
    scene = world.scene
    beside = _wall(world, -DEPTH)  # 5 cm from the right wall, never touched this step
    scene.teleport_box(0, beside)
    target = scene.box_centers()[2]
    start = target - np.array([1.5, 0.0])
    scene.set_robot_pose(*start, 0.0)
    r = world.step(path=np.stack([start, target + np.array([0.5, 0.0])]))  # pushes box 2: pymunk and settling run
    assert r.contact_steps > 0 and r.max_box_displacement > 0.1
    assert np.array_equal(scene.box_centers()[0], beside), "an untouched box near a wall was moved"
    assert r.teleports == 0

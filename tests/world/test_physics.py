"""The pymunk scene against the reference numbers (HERD_REFERENCE.md §1, §3)."""

import math

import numpy as np
import pymunk
import pytest

from herd.world.config import PhysicsConfig
from herd.world.layout import sample_layout
from herd.world.physics import BOX_TYPE, ROBOT_TYPE, STATIC_TYPE, PhysicsScene


@pytest.fixture
def scene():
    layout = sample_layout("small_empty", np.random.RandomState(0))
    layout.box_centers = np.array([[-3.0, 0.0]])
    layout.robot_start = np.array([0.0, 0.0, 0.0])
    return PhysicsScene(layout, PhysicsConfig())


def test_space_is_quasi_static_with_reference_solver_settings(scene):
    space = scene.space
    assert space.damping == 0.0 and tuple(space.gravity) == (0.0, 0.0) and space.iterations == 10
    box = scene.boxes[0]
    box.velocity = (1.0, 0.0)
    scene.step()
    assert box.position.x == pytest.approx(-3.0 + 0.002)  # moves one step...
    assert tuple(box.velocity) == (0.0, 0.0)  # ...then damping 0 removes the velocity
    scene.step(5)
    assert box.position.x == pytest.approx(-3.0 + 0.002)


def test_box_shape_mass_and_material(scene):
    shape = next(iter(scene.boxes[0].shapes))
    assert shape.radius == 0.02 and shape.friction == 1.0 and shape.elasticity == 0.01
    assert shape.collision_type == BOX_TYPE
    # pymunk's area includes the rounding radius: 0.44^2 + 4 * 0.44 * 0.02 + pi * 0.02^2
    assert scene.boxes[0].mass == pytest.approx(0.001 * (0.44**2 + 4 * 0.44 * 0.02 + math.pi * 0.02**2))
    assert scene.boxes[0].angle == 0.0  # axis-aligned at start (reference quirk)


def test_robot_is_kinematic_with_main_body_bumper_and_wheels(scene):
    robot = scene.robot
    assert robot.body_type == pymunk.Body.KINEMATIC
    verts = [tuple(round(c, 6) for c in v) for v in scene.robot_main.get_vertices()]
    assert verts == [(-0.285, -0.35), (0.285, -0.35), (0.285, 0.35), (-0.285, 0.35)]
    assert scene.robot_main.collision_type == ROBOT_TYPE and scene.robot_main.friction == 1.0
    parts = [s for s in robot.shapes if s is not scene.robot_main]
    assert len(parts) == 5  # bumper and 4 wheels
    assert all(s.radius == 0.02 and s.friction == 0.0 and s.collision_type == 0 for s in parts)
    bumper = max(parts, key=lambda s: max(v.x for v in s.get_vertices()))
    assert sorted(tuple(round(c, 6) for c in v) for v in bumper.get_vertices()) == sorted(
        [(0.31, -0.53), (0.2, -0.39), (0.2, 0.39), (0.31, 0.53)]
    )


def test_statics_are_walls_and_fillets_with_the_reference_radii(scene):
    statics = [s for s in scene.space.shapes if s.body is scene.space.static_body]
    assert all(s.collision_type == STATIC_TYPE and s.friction == 1.0 for s in statics)
    assert sorted({s.radius for s in statics}) == [0.0, 0.02]  # walls sharp, corner fillets rounded
    assert len([s for s in statics if s.radius == 0.02]) == 9  # 3 triangles at each of 3 corners


def test_walls_push_a_penetrating_box_out(scene):
    box = scene.boxes[0]
    box.position = (-5.0 + 0.22 - 0.05, 0.0)  # 5 cm into the left wall (x = -5)
    scene.step()
    assert box.position.x >= -5.0 + 0.22 - 0.002


def test_only_the_main_body_flags_a_collision(scene):
    # the bumper (front, x up to 0.31) overlapping the right wall (x = 5) does not flag
    scene.set_robot_pose(5.0 - 0.30, 0.0, 0.0)
    scene.robot_hit_obstacle = False
    scene.step()
    assert not scene.robot_hit_obstacle
    # the main body (x up to 0.285) overlapping it does, and is pushed back out
    scene.set_robot_pose(5.0 - 0.27, 0.0, 0.0)
    scene.step()
    assert scene.robot_hit_obstacle
    assert scene.robot.position.x <= 5.0 - 0.285 + 1e-6

"""The scripted demonstrator reaches its goals without touching walls, records the reference's points,
goes around a box it would push uselessly, pushes one it can nudge home, and is deterministic."""

from __future__ import annotations

import math

import numpy as np
import pytest
from one_box_room import one_box_room

from herd.data.recording import RECORD_SPACING
from herd.data.scripted_demonstrator import ScriptedDemonstrator
from herd.policies.goal_source import make_goal_source
from herd.world import BoxDeliveryWorld

CFG = {"layout": "large_empty", "inactivity_cutoff": 10**9}


def _drives(seed: int, n: int) -> list:
    world = BoxDeliveryWorld(CFG, seed=seed)
    world.reset()
    goals = make_goal_source(CFG, None, 0.0, np.random.default_rng(seed))
    demonstrator = ScriptedDemonstrator()
    return [demonstrator.drive(world, goals(world)) for _ in range(n)]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_reaches_heuristic_goals_without_static_collisions(seed):
    drives = _drives(seed, 8)
    assert all(d.reached for d in drives), [d.info for d in drives if not d.reached]
    assert not any(d.info["collision"] for d in drives)


def test_points_every_spacing_with_the_goal_last():
    drive = next(d for d in _drives(3, 8) if d.num_points >= 5)
    pts = drive.positions[:-1]
    gaps = np.hypot(*np.diff(pts, axis=0).T)
    # straight-line spacing from the last record: 0.3 m reached within one physics step (1.2 mm)
    assert np.all(gaps >= RECORD_SPACING - 1e-9) and np.all(gaps < RECORD_SPACING + 0.0013), gaps
    assert np.array_equal(drive.positions[-1], drive.goal)
    assert drive.states.shape == (drive.num_points, 24)
    for xy, state in zip(pts, drive.states, strict=False):  # the state is the one at that point
        assert np.allclose(state[:8].reshape(4, 2).mean(axis=0), xy, atol=1e-5)


def test_goes_around_a_box_on_the_straight_route_that_a_push_would_move_away_from_home():
    # the receptacle is at (4.25, 4.25); pushing this box along -x takes it further away
    robot, box, goal = (3.0, -2.0, math.pi), (0.0, -2.0), np.array([-3.0, -2.0])
    world = one_box_room(robot, box)
    drive = ScriptedDemonstrator().drive(world, goal)
    assert drive.reached and drive.info["boxes_disturbed"] == 0
    assert np.min(np.hypot(*(drive.positions[:-1] - box).T)) > 0.9  # kept clear of the box
    assert drive.info["odometry"] < 1.3 * 6.0  # a modest detour
    shortest = one_box_room(robot, box)
    shortest.step(path=shortest.plan_path(goal))
    assert np.hypot(*(shortest.scene.box_centers()[0] - box)) > 0.1  # the plain shortest path pushes it


def test_nudges_a_box_on_the_way_that_a_push_brings_home():
    robot, box, goal = (-2.0, 1.0, 0.3), (0.25, 1.75), np.array([2.5, 2.5])
    world = one_box_room(robot, box)
    drive = ScriptedDemonstrator().drive(world, goal)
    assert drive.reached and drive.info["boxes_disturbed"] == 1 and drive.info["box_progress"] > 0.3
    avoid = one_box_room(robot, box)  # nudging off (the full weight): it goes around instead
    assert ScriptedDemonstrator(nudge_weight=3.0).drive(avoid, goal).info["boxes_disturbed"] == 0


def test_goal_on_a_wall_is_reached_and_a_corner_goal_ends_short_without_touching():
    world = one_box_room((0.0, 0.0, 0.0), (-3.0, -3.0))
    wall = ScriptedDemonstrator().drive(world, np.array([5.0, 0.5]))  # on the wall's face: clipped goals
    assert wall.reached and not wall.info["collision"] and wall.info["wall_gap"] > 0.1  # bumper to wall
    corner = ScriptedDemonstrator().drive(world, np.array([4.95, -4.95]))  # inside a corner fillet
    assert not corner.reached and not corner.info["collision"] and corner.info["wall_gap"] > 0.05
    assert np.hypot(*(world.robot_pose[:2] - (4.95, -4.95))) < 1.8  # it went as far as was safe


def test_same_seed_gives_the_same_drives():
    a, b = _drives(5, 3), _drives(5, 3)
    for da, db in zip(a, b, strict=True):
        assert np.array_equal(da.positions, db.positions) and np.array_equal(da.states, db.states)


def test_settings_are_named_checked_and_recorded():
    d = ScriptedDemonstrator(turn_radius=1.5)
    assert d.settings["turn_radius"] == 1.5 and d.settings["record_spacing"] == RECORD_SPACING
    with pytest.raises(ValueError, match="unknown scripted demonstrator setting"):
        ScriptedDemonstrator(radius=1.0)
    with pytest.raises(ValueError, match="turn_radius"):
        ScriptedDemonstrator(turn_radius=0.0)


def test_overhead_frames_are_recorded_when_asked():
    world = BoxDeliveryWorld(CFG, seed=7)
    world.reset()
    drive = ScriptedDemonstrator(overhead=True).drive(world, world.robot_pose[:2] * 0 + (2.0, -2.0))
    assert drive.overhead.shape == (drive.num_points, 96, 96) and drive.overhead.dtype == np.uint8

"""Collision flag, paper-era stop rule and heading test on scripted wall contacts (reference §1, §6.2)."""

import math

import numpy as np
import pytest

from herd.world import BoxDeliveryWorld, physics
from herd.world import controller as ctl
from herd.world.config import ControllerConfig

# Robot pose and path in small_empty (10 x 5 m, walls at x = +-5, y = +-2.5), boxes parked out of the way.
NO_TOUCH = ((0.0, 0.5, 0.0), [[0.0, 0.5], [2.0, 0.5]])
TOUCH_AND_REST = ((3.5, 0.5, 0.0), [[3.5, 0.5], [6.0, 0.5]])  # drives into the right wall and is blocked
# a corner scrapes the wall while the robot turns in place, then it drives off
TURN_THEN_LEAVE = ((4.6, 0.0, 0.0), [[4.6, 0.0], [2.0, 0.0]])  # scrapes the wall turning in place, drives off
SLIDE = ((2.0, 1.9, 0.0), [[2.0, 1.9], [3.5, 2.3]])  # grazes the top wall and slides along it


@pytest.fixture
def contact_calls(monkeypatch):
    """Every value the robot-static contact handler writes to the flag, in order."""
    calls: list[bool] = []
    handler = physics._robot_wall

    def spy(arbiter, space, scene):
        handler(arbiter, space, scene)
        calls.append(scene.robot_hit_obstacle)

    monkeypatch.setattr(physics, "_robot_wall", spy)
    return calls


def _drive(case, flag="last", stop="main"):
    config = {"layout": "small_empty", "physics": {"collision_flag": flag}, "controller": {"stop_rule": stop}}
    world = BoxDeliveryWorld(config, seed=0)
    world.reset()
    for i in range(len(world.scene.boxes)):
        world.scene.teleport_box(i, np.array([-3.5 + 0.5 * i, -2.0]))
    pose, path = case
    world.scene.set_robot_pose(*pose)
    world.scene.space.reindex_shapes_for_body(world.scene.robot)
    return world.step(path=np.array(path, dtype=float))


@pytest.mark.parametrize(
    "case, last, any_",
    [(NO_TOUCH, False, False), (TOUCH_AND_REST, False, True), (TURN_THEN_LEAVE, True, True), (SLIDE, False, True)],
    ids=["no_touch", "touch_and_rest", "turn_then_leave", "slide"],
)
def test_collision_flag_is_the_last_contact_call_by_default_and_any_contact_as_an_option(
    contact_calls, case, last, any_
):
    r = _drive(case)
    assert r.collision == (contact_calls[-1] if contact_calls else False)  # settling's calls included
    assert r.collision is last
    contact_calls.clear()
    assert _drive(case, flag="any").collision is any_


def test_a_blocked_robot_stops_with_the_collision_stop_and_its_settling_call_clears_the_flag(contact_calls):
    r = _drive(TOUCH_AND_REST)
    assert r.stop_reason == "collision"
    assert contact_calls[0] and not contact_calls[-1]  # penetrating while driving, not after stopping


def test_flag_over_random_steps_is_the_last_call_of_each_step(contact_calls):
    world = BoxDeliveryWorld({"layout": "small_columns"}, seed=2)
    world.reset()
    flagged = 0
    for action in np.random.default_rng(2).integers(0, 9216, size=40):
        contact_calls.clear()
        r = world.step(int(action))
        assert r.collision == (contact_calls[-1] if contact_calls else False)
        flagged += r.collision
        if r.terminated or r.truncated:
            world.reset()
    assert 0 < flagged < 40


def test_paper_stop_rule_ends_a_path_at_wall_contact_away_from_the_previous_waypoint():
    main = _drive(SLIDE, stop="main")
    paper = _drive(SLIDE, stop="paper")
    assert main.stop_reason == "finished"
    assert paper.stop_reason == "collision"
    assert paper.robot_distance < main.robot_distance - 0.1
    # far from any wall both rules drive the same path
    assert _drive(NO_TOUCH, stop="paper").robot_distance == _drive(NO_TOUCH, stop="main").robot_distance


def test_paper_stop_rule_reads_the_flag_a_contact_left_during_free_motion():
    """No contact call runs in free motion; the flag a contact left stays and still stops the robot there."""
    p = ctl.controller_params(ControllerConfig(stop_rule="paper"), 0.002, 0.63, 0.33)
    path = np.array([[0.0, 0.0], [3.0, 0.0]])
    st, pose = ctl.new_state(), np.array([0.0, 0.0, 0.0])
    ctl.advance_free(path, ctl.path_headings(path), st, pose, np.zeros((0, 3)), np.zeros((0, 4, 2)), p, True)
    assert st[ctl.STATUS] == ctl.COLLISION_STOP
    assert ctl.PAPER_STOP_DISTANCE < pose[0] < ctl.PAPER_STOP_DISTANCE + 0.002


def test_unknown_stop_rule_and_collision_flag_are_rejected():
    with pytest.raises(ValueError, match="stop_rule"):
        BoxDeliveryWorld({"controller": {"stop_rule": "strict"}})
    with pytest.raises(ValueError, match="collision_flag"):
        BoxDeliveryWorld({"physics": {"collision_flag": "first"}})


def _arrives(wrap: bool, heading: float, path_heading: float) -> bool:
    """Does one physics step that ends 5 cm short of the waypoint, at `heading`, count as arrival?"""
    p = ctl.controller_params(ControllerConfig(wrap_heading_test=wrap), 0.002, 0.63, 0.33)
    path = np.array([[0.0, 0.0], [math.cos(path_heading), math.sin(path_heading)]])
    st = ctl.new_state()
    x1, y1 = 0.95 * path[1]
    status = ctl.finish(path, ctl.path_headings(path), st, 0.0, 0.0, x1, y1, heading, False, p)
    return status == ctl.FINISHED


def test_reference_heading_test_wraps_the_heading_but_not_the_difference():
    # pymunk's angle is unbounded: three turns on, the reference still arrives (the heading is wrapped) ...
    assert _arrives(False, 6 * math.pi + 0.01, 0.0)
    # ... but across +-pi the unwrapped difference is ~2 pi, so it does not (reference quirk 8) ...
    assert not _arrives(False, math.pi - 0.01, -math.pi + 0.01)
    # ... and the default fix wraps the difference too
    assert _arrives(True, math.pi - 0.01, -math.pi + 0.01)
    assert _arrives(True, 6 * math.pi + 0.01, 0.0)

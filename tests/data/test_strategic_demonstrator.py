"""The strategic demonstrator pushes a box home on the way when it pays, leaves one alone when it does not,
still reaches its goals, picks the best-scoring simulated candidate, and is deterministic."""

from __future__ import annotations

import math

import numpy as np
import pytest
from one_box_room import one_box_room

from herd.collect import DEMONSTRATORS
from herd.data.scripted_demonstrator import ScriptedDemonstrator
from herd.data.strategic_demonstrator import StrategicDemonstrator
from herd.policies.goal_source import make_goal_source
from herd.world import BoxDeliveryWorld

CFG = {"layout": "large_empty", "inactivity_cutoff": 10**9}


def test_pushes_a_box_home_on_the_way_where_the_avoider_goes_around():
    # the receptacle is at (4.25, 4.25): this box, beside the way to the goal, is worth a short push home
    robot, box, goal = (-2.0, 2.0, 0.0), (1.0, 3.0), np.array([3.0, 2.0])
    strategic = StrategicDemonstrator().drive(one_box_room(robot, box), goal)
    avoid = ScriptedDemonstrator().drive(one_box_room(robot, box), goal)
    assert strategic.reached and avoid.reached
    assert strategic.info["strategy"] == "push" and strategic.info["box_progress"] > 2.0
    assert avoid.info["box_progress"] < 0.1
    extra = strategic.info["odometry"] - avoid.info["odometry"]  # what the push cost in metres ...
    assert strategic.info["box_progress"] > extra  # ... is less than the box distance it removed


def test_leaves_a_box_alone_when_pushing_it_home_costs_more_than_it_saves():
    # the box lies on the way but pushing it home is a long detour from a goal in the other direction
    robot, box, goal = (3.0, -2.0, math.pi), (0.0, -2.0), np.array([-3.0, -2.0])
    drive = StrategicDemonstrator().drive(one_box_room(robot, box), goal)
    assert drive.reached and drive.info["strategy"] == "avoid" and abs(drive.info["box_progress"]) < 0.05


def test_reaches_heuristic_goals_and_drives_the_best_scoring_candidate():
    world = BoxDeliveryWorld(CFG, seed=4)
    world.reset()
    goals = make_goal_source(CFG, None, 0.0, np.random.default_rng(4))
    demonstrator = StrategicDemonstrator()
    drives = [demonstrator.drive(world, goals(world)) for _ in range(3)]
    assert all(d.reached for d in drives) and not any(d.info["collision"] for d in drives)
    outcomes = demonstrator.last_outcomes  # of the last drive, best first
    kept = [o for o in outcomes if o.reached and not o.collision and o.odometry <= demonstrator.config.max_length]
    best = max(kept, key=lambda o: o.score)
    assert drives[-1].info["score"] == best.score and drives[-1].info["strategy"] == best.name.split(" ")[0]
    assert drives[-1].info["odometry"] == pytest.approx(best.odometry)  # the drive is the simulated one


def test_same_state_and_goal_give_the_same_drive():
    def drive():
        world = BoxDeliveryWorld(CFG, seed=2)
        world.reset()
        goal = make_goal_source(CFG, None, 0.0, np.random.default_rng(2))(world)
        return StrategicDemonstrator().drive(world, goal)

    a, b = drive(), drive()
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.states, b.states)


def test_settings_are_checked_and_registered_for_collection():
    d = StrategicDemonstrator(metre_price=1.0, turn_radius=1.5)  # its own and the avoider's settings
    assert d.settings["strategy"]["metre_price"] == 1.0 and d.settings["turn_radius"] == 1.5
    with pytest.raises(ValueError, match="unknown strategic demonstrator setting"):
        StrategicDemonstrator(price=1.0)
    with pytest.raises(ValueError, match="metre_price"):
        StrategicDemonstrator(metre_price=-1.0)
    assert isinstance(DEMONSTRATORS["strategic"](), StrategicDemonstrator)
    assert isinstance(DEMONSTRATORS["avoid"](), ScriptedDemonstrator)

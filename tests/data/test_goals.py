"""Goal sources: heuristic goals are policy-like (map pixels, mostly at boxes) and reachable; a checkpoint's
goal is the last shortest-path waypoint of its greedy pixel; epsilon gives raw random pixels."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from herd.data.goals import MIN_GOAL_DISTANCE, pixel_of
from herd.policies.goal_source import make_goal_source
from herd.world import BoxDeliveryWorld

CFG = {"layout": "large_empty", "inactivity_cutoff": 10**9}
CHECKPOINT = Path(__file__).parents[2] / "experiments/sam_small_empty/seed0/checkpoint_best"


def test_heuristic_goals_are_reachable_map_pixels_mostly_near_boxes():
    world = BoxDeliveryWorld(CFG, seed=0)
    world.reset()
    source = make_goal_source(CFG, None, 0.0, np.random.default_rng(0))
    field = world.planner.field_from(world.robot_pose[:2])
    kinds, near_box = [], 0
    for _ in range(120):
        goal = source(world)
        kinds.append(source.last_kind)
        assert np.array_equal(goal, world.goal_from_action(pixel_of(world, goal)))  # a policy could pick it
        assert np.hypot(*(goal - world.robot_pose[:2])) >= MIN_GOAL_DISTANCE
        cell = world.planner.snap_source(goal)
        assert cell == tuple(field.source) or field.dist[cell] > 0  # connected to the robot
        near_box += np.min(np.hypot(*(world.scene.box_centers() - goal).T)) < 1.6
    share = {k: kinds.count(k) / len(kinds) for k in set(kinds)}
    assert 0.35 < share["push"] < 0.65 and 0.15 < share["approach"] < 0.45 and 0.05 < share["free"] < 0.35
    assert near_box / len(kinds) > 0.7


def test_epsilon_one_gives_raw_pixels_and_bad_epsilon_is_refused():
    world = BoxDeliveryWorld(CFG, seed=1)
    world.reset()
    source = make_goal_source(CFG, None, 1.0, np.random.default_rng(3))
    rng = np.random.default_rng(3)
    for _ in range(5):
        rng.random()
        assert np.array_equal(source(world), world.goal_from_action(int(rng.integers(9216))))
    with pytest.raises(ValueError, match="epsilon"):
        make_goal_source(CFG, None, 1.5, np.random.default_rng(0))


def test_the_same_rng_seed_gives_the_same_goals():
    goals = []
    for _ in range(2):
        world = BoxDeliveryWorld(CFG, seed=2)
        world.reset()
        source = make_goal_source(CFG, None, 0.1, np.random.default_rng(9))
        goals.append([source(world) for _ in range(10)])
    assert np.array_equal(np.array(goals[0]), np.array(goals[1]))


@pytest.mark.skipif(not CHECKPOINT.exists(), reason="the shipped SAM checkpoint is missing")
def test_checkpoint_goal_is_the_last_waypoint_of_its_greedy_pixel():
    import torch
    from tensordict import TensorDict

    world = BoxDeliveryWorld(CFG, seed=3)
    world.reset()
    source = make_goal_source(CFG, str(CHECKPOINT), 0.0, np.random.default_rng(0))
    goal = source(world)
    obs = torch.from_numpy(world.observe()["observation"])
    with torch.no_grad():
        action = int(source.actor(TensorDict({"observation": obs}, batch_size=[]))["action"])
    assert source.last_action == action and source.last_kind == "policy"
    assert np.array_equal(goal, world.action_path(action)[-1])

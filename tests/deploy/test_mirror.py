"""Poses in, observation out: a mirror placed at a simulator state's poses observes exactly what the simulator does."""

import math

import numpy as np
import pytest

from herd.deploy.mirror import MirrorEnv
from herd.deploy.scene import PoseMemory, Room, Scene
from herd.world import BoxDeliveryWorld, WorldConfig


def scene_of(world: BoxDeliveryWorld, wrap: bool = False) -> Scene:
    """What a perfect camera reports of the world: robot pose and each remaining box's pose by id."""
    robot = world.robot_pose.copy()
    if wrap:  # a camera reports the heading in [-pi, pi); the simulator's angle accumulates
        robot[2] = (robot[2] + math.pi) % (2 * math.pi) - math.pi
    boxes = {int(i): p for i, p in zip(world.scene.box_ids, world.scene.box_poses(), strict=True)}
    return Scene(time=0.0, robot=robot, boxes=boxes)


def sim_states(layout: str, seed: int, steps: int):
    """(world, its observation) after each of `steps` random shortest-path pushes."""
    world = BoxDeliveryWorld(WorldConfig(layout=layout))
    obs = world.reset(seed)
    rng = np.random.default_rng(seed)
    yield world, obs
    for _ in range(steps):
        res = world.step(action=int(rng.integers(9216)))
        yield world, res.obs
        if res.terminated or res.truncated:
            return


@pytest.mark.parametrize(("layout", "seed"), [("small_empty", 0), ("small_empty", 5), ("large_columns", 3)])
def test_observation_from_poses_equals_the_simulators(layout: str, seed: int) -> None:
    mirror = None
    states = 0
    for world, obs in sim_states(layout, seed, 6):
        if mirror is None:
            mirror = MirrorEnv(Room.from_layout(world.layout), world.config)
        got = mirror.sync(scene_of(world))
        for key in ("observation", "state", "robot_pose"):
            np.testing.assert_array_equal(got[key], obs[key], err_msg=f"{key} after {states} steps")
        states += 1
    assert states >= 4


def test_wrapped_heading_gives_the_same_observation_but_for_rounding() -> None:
    for world, obs in sim_states("small_empty", 2, 4):
        mirror = MirrorEnv(Room.from_layout(world.layout), world.config)
        got = mirror.sync(scene_of(world, wrap=True))
        assert np.mean(got["observation"] != obs["observation"]) < 1e-3
        np.testing.assert_allclose(got["state"], obs["state"], atol=1e-5)


def test_a_box_in_the_receptacle_leaves_the_mirror_and_counts_as_delivered() -> None:
    room = Room.named("small_empty")
    inside = np.r_[room.receptacle.mean(axis=0), 0.0]
    mirror = MirrorEnv(room, WorldConfig())
    scene = Scene(time=0.0, robot=[0.0, 0.0, 0.0], boxes={3: [-2.0, 0.0, 0.0], 7: [1.0, -1.0, 0.3]})
    before = mirror.sync(scene)
    scene.boxes[7] = inside
    after = mirror.sync(scene)
    assert mirror.delivered == {7} and mirror.world.num_boxes_left == 1
    assert not np.array_equal(before["state"], after["state"])


def test_scene_errors_name_the_problem() -> None:
    mirror = MirrorEnv(Room.named("small_empty"), WorldConfig())
    with pytest.raises(ValueError, match="no robot pose"):
        mirror.sync(Scene(time=0.0, robot=None, boxes={}))
    mirror.sync(Scene(time=0.0, robot=[0, 0, 0], boxes={1: [1, 1, 0]}))
    with pytest.raises(ValueError, match=r"boxes \[2\] were not in the first scene"):
        mirror.sync(Scene(time=1.0, robot=[0, 0, 0], boxes={1: [1, 1, 0], 2: [2, 1, 0]}))
    with pytest.raises(ValueError, match="box 4 must be 3 finite numbers"):
        Scene(time=0.0, robot=[0, 0, 0], boxes={4: [1, float("nan"), 0]})
    with pytest.raises(ValueError, match="draws its obstacles per room"):
        Room.named("small_columns")


def test_pose_memory_keeps_an_unseen_box_with_its_age_and_drops_an_unseen_robot() -> None:
    memory = PoseMemory()
    memory.update(1.0, [0, 0, 0], {1: [1, 1, 0], 2: [2, 2, 0]})
    scene = memory.update(1.5, None, {1: [1.1, 1, 0]})
    assert scene.robot is None and scene.robot_age == pytest.approx(0.5)
    np.testing.assert_array_equal(scene.boxes[2], [2, 2, 0])
    assert scene.box_ages == {1: 0.0, 2: pytest.approx(0.5)}

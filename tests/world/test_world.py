import math
import subprocess
import sys

import numpy as np
import pytest

from herd.world import BoxDeliveryWorld, WorldConfig
from herd.world.layout import LAYOUT_NAMES


def _run(layout: str, seed: int, steps: int) -> list[tuple]:
    world = BoxDeliveryWorld({"layout": layout}, seed=seed)
    world.reset()
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(steps):
        r = world.step(int(rng.integers(0, 9216)))
        out.append((r.obs["robot_pose"].tobytes(), world.scene.box_poses().tobytes(), r.reward))
        if r.terminated or r.truncated:
            world.reset()
    return out


def test_observation_keys_shapes_and_dtypes():
    world = BoxDeliveryWorld({"layout": "small_columns"}, seed=1)
    obs = world.reset()
    assert obs["observation"].shape == (4, 96, 96) and obs["observation"].dtype == np.uint8
    assert obs["state"].shape == (24,) and obs["state"].dtype == np.float32
    assert obs["robot_pose"].shape == (3,) and obs["robot_pose"].dtype == np.float32


def test_same_seed_gives_bit_identical_episode():
    assert _run("small_columns", 3, 6) == _run("small_columns", 3, 6)


def test_same_seed_is_identical_across_processes():
    code = (
        "import sys, hashlib; sys.path.insert(0, '.');"
        "from tests.world.test_world import _run;"
        "print(hashlib.sha256(repr(_run('large_divider', 5, 4)).encode()).hexdigest())"
    )
    digests = {
        subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
        for _ in range(2)
    }
    assert len(digests) == 1
    import hashlib

    assert digests.pop().strip() == hashlib.sha256(repr(_run("large_divider", 5, 4)).encode()).hexdigest()


def test_room_and_box_count_follow_each_reset_of_the_mixed_layout():
    world = BoxDeliveryWorld({"layout": "large_mixed"}, seed=0)
    names = set()
    for _ in range(6):
        world.reset()
        names.add(world.layout.name)
        assert world.num_boxes_left == 20 and world.geom.rows == 232
    assert names == {"large_columns", "large_divider"}


@pytest.mark.parametrize("bad", [-1, 9216, 1.5])
def test_bad_action_is_one_clear_error(bad):
    world = BoxDeliveryWorld(seed=0)
    world.reset()
    with pytest.raises(ValueError, match="0..9215"):
        world.step(bad)


@pytest.mark.parametrize(
    ("path", "match"),
    [([[0.0, 0.0]], "at least 2"), ([[0.0, 0.0], [np.nan, 1.0]], "NaN"), ([0.0, 1.0, 2.0], "shape")],
)
def test_bad_path_is_one_clear_error(path, match):
    world = BoxDeliveryWorld(seed=0)
    world.reset()
    with pytest.raises(ValueError, match=match):
        world.step(path=np.array(path))


def test_unknown_layout_and_bad_options_are_rejected():
    with pytest.raises(ValueError, match="tiny_room"):
        BoxDeliveryWorld({"layout": "tiny_room"})
    with pytest.raises(ValueError, match="unknown world option"):
        WorldConfig.from_dict({"layuot": "small_empty"})
    with pytest.raises(ValueError, match="physics.dt"):
        BoxDeliveryWorld({"physics": {"dt": -1.0}})


def test_explicit_path_is_followed_and_distance_is_the_chord():
    world = BoxDeliveryWorld({"layout": "small_empty"}, seed=2)
    world.reset()
    world.scene.set_robot_pose(-3.0, 0.0, 0.0)
    for i in range(len(world.scene.boxes)):  # clear the way
        world.scene.teleport_box(i, np.array([4.0 + 0.0 * i, -2.0 + 0.45 * (i % 10)]))
    r = world.step(path=np.array([[-3.0, 0.0], [-1.0, 0.0], [-1.0, -1.5]]))
    pose = r.obs["robot_pose"]
    assert np.hypot(pose[0] + 1.0, pose[1] + 1.5) < 0.6
    assert abs(math.remainder(pose[2] + math.pi / 2, 2 * math.pi)) < math.radians(10)
    assert 1.0 < r.robot_distance <= r.odometry + 1e-6
    assert r.ministeps == pytest.approx(r.robot_distance / 2.5)
    assert r.reward == pytest.approx(sum(r.reward_terms.values()))


@pytest.mark.parametrize("distance", ["chord", "odometry"])
def test_reward_distance_picks_what_the_penalty_and_the_discount_charge(distance):
    reward = {"progress": "max", "step_distance_penalty": True, "distance": distance}
    world = BoxDeliveryWorld({"layout": "small_empty", "reward": reward}, seed=2)
    world.reset()
    world.scene.set_robot_pose(-3.0, 0.0, 0.0)
    for i in range(len(world.scene.boxes)):  # clear the way
        world.scene.teleport_box(i, np.array([4.0, -2.0 + 0.45 * (i % 10)]))
    r = world.step(path=np.array([[-3.0, 0.0], [-2.0, 0.0], [-2.0, -0.5], [-1.0, -0.5], [-1.0, -1.5]]))
    charged = r.odometry if distance == "odometry" else r.robot_distance
    assert r.odometry > r.robot_distance + 0.3  # the chords of a zig-zag miss part of what was driven
    assert r.ministeps == pytest.approx(charged / 2.5)
    assert r.reward_terms["step_distance"] == pytest.approx(-0.025 * charged)


@pytest.mark.parametrize("terminal", [0.0, 10.0])
def test_pushing_a_box_into_the_receptacle_delivers_it_and_the_last_one_terminates(terminal):
    world = BoxDeliveryWorld({"layout": "small_empty", "reward": {"terminal": terminal}}, seed=0)
    world.reset()
    scene = world.scene
    while len(scene.boxes) > 1:
        scene.remove_box(len(scene.boxes) - 1)
    world._box_dist = world._box_distances()
    scene.teleport_box(0, np.array([2.5, 1.75]))
    scene.set_robot_pose(1.2, 1.75, 0.0)
    r = world.step(path=np.array([[1.2, 1.75], [5.0, 1.75]]))
    assert r.boxes_delivered == 1 and r.boxes_total == 1
    assert r.reward_terms["delivery"] == 1.0 and r.reward_terms["progress"] > 0
    assert r.reward_terms["terminal"] == terminal  # paid once, with the last box
    assert r.terminated and not r.truncated
    with pytest.raises(RuntimeError, match="reset"):
        world.step(0)


def test_inactivity_cutoff_ends_the_episode():
    world = BoxDeliveryWorld({"layout": "small_empty", "inactivity_cutoff": 3}, seed=0)
    world.reset()
    results = [world.step(48 * 96 + 48) for _ in range(3)]  # the centre pixel: stay put
    assert [r.truncated for r in results] == [False, False, True]
    assert results[-1].terminated  # the reference treats inactivity as terminal
    assert all(r.robot_distance < 0.05 for r in results)


@pytest.mark.parametrize("seed", [11, 12, 13])
@pytest.mark.parametrize("layout", LAYOUT_NAMES)
def test_fuzz_random_actions_and_paths_keep_the_world_sane(layout, seed):
    world = BoxDeliveryWorld({"layout": layout}, seed=seed)
    world.reset()
    rng = np.random.default_rng(seed)
    half = np.array([world.layout.room_length, world.layout.room_width]) / 2
    limit = world.config.controller.step_limit
    teleports = 0
    for i in range(40):
        if i % 2:
            n = int(rng.integers(2, 6))
            pts = rng.uniform(-half - 1, half + 1, size=(n, 2))
            pts[0] = world.robot_pose[:2]
            r = world.step(path=pts)
        else:
            r = world.step(int(rng.integers(0, 9216)))
        assert r.physics_steps <= limit
        assert np.isfinite(r.reward) and all(np.isfinite(list(r.reward_terms.values())))
        assert np.all(np.isfinite(r.obs["state"])) and np.all(np.isfinite(r.obs["robot_pose"]))
        boxes = world.scene.box_centers()
        assert np.all(np.abs(boxes) <= half + 0.05), "box left the room"
        for b in range(len(boxes)):
            assert not world.scene.box_in_static(b), "box left inside a static obstacle after settling"
        teleports += r.teleports
        if r.terminated or r.truncated:
            world.reset()
            half = np.array([world.layout.room_length, world.layout.room_width]) / 2
    # the reference moves a stuck box a few times per 1,000 steps; the old check moved ~20 per 40 steps
    assert teleports <= 4


def test_action_path_is_what_step_follows():
    world = BoxDeliveryWorld({"layout": "small_columns"}, seed=4)
    world.reset()
    path = world.action_path(1234)
    assert np.array_equal(world.step(1234).path, path)


def test_free_motion_skipping_keeps_the_robot_path_bit_identical():
    from herd.bench.free_motion import compare

    row = compare("small_columns", episodes=1, steps=5)
    assert row["steps_compared"] == 5
    assert row["robot_max_diff_m"]["100"] == 0.0
    assert row["box_max_diff_m"]["50"] < 1e-6

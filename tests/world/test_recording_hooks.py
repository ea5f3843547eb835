"""The world's recording and teleoperation hooks: a recorder never changes the motion, records every
0.3 m with the state of that moment; a velocity command runs one control period through the physics;
a snapshot restores the same scene twice over."""

from __future__ import annotations

import math

import numpy as np
import pytest

from herd.world import BoxDeliveryWorld
from herd.world.recorder import MotionRecorder

CFG = {"layout": "large_empty", "inactivity_cutoff": 10_000}


def _drive(recording: bool, skip: bool = True, steps: int = 6) -> tuple[list[bytes], list[MotionRecorder]]:
    world = BoxDeliveryWorld({**CFG, "physics": {"skip_free_motion": skip}}, seed=3)
    world.reset()
    rng = np.random.default_rng(0)
    poses, recorders = [], []
    for _ in range(steps):
        rec = MotionRecorder() if recording else None
        world.step(int(rng.integers(0, 9216)), recorder=rec)
        poses.append(world.robot_pose.tobytes() + world.scene.box_poses().tobytes())
        recorders.append(rec)
    return poses, recorders


@pytest.mark.parametrize("skip", [True, False])
def test_a_recorder_does_not_change_the_motion(skip):
    plain, _ = _drive(False, skip)
    recorded, recorders = _drive(True, skip)
    assert plain == recorded  # robot and boxes bit-identical
    assert sum(len(r) for r in recorders) > 20  # and it did record along the way


def test_points_are_recorded_every_spacing_with_the_state_of_that_moment():
    world = BoxDeliveryWorld(CFG, seed=1)
    world.reset()
    start = world.robot_pose[:2].copy()
    rec = MotionRecorder(spacing=0.3, overhead=True)
    goal = start + 3.0 * np.array([math.cos(world.robot_pose[2]), math.sin(world.robot_pose[2])])
    world.step(path=np.stack([start, np.clip(goal, -4.0, 4.0)]), recorder=rec)
    pts = np.array(rec.positions)
    assert len(pts) >= 4
    gaps = np.hypot(*np.diff(np.vstack([start, pts]), axis=0).T)
    # a record falls due at the first physics step past 0.3 m (the robot moves 1.2 mm per step)
    assert np.all(gaps >= 0.3) and np.all(gaps < 0.3 + 0.0013), gaps
    for xy, state in zip(pts, rec.states, strict=True):
        # the state's first 8 numbers are the robot's main-body corners at that moment
        assert np.allclose(state[:8].reshape(4, 2).mean(axis=0), xy, atol=1e-5)
    assert len(rec.overhead) == len(pts) and rec.overhead[0].shape == (96, 96)


def test_overhead_channel_is_observation_channel_zero():
    world = BoxDeliveryWorld(CFG, seed=2)
    obs = world.reset()
    assert np.array_equal(world.overhead_channel(), obs["observation"][0])
    assert np.array_equal(world.low_dim_state(), obs["state"])


def _facing_wall_world() -> BoxDeliveryWorld:
    world = BoxDeliveryWorld(CFG, seed=4)
    world.reset()
    for i in reversed(range(1, world.num_boxes_left)):  # one box, far away: only the wall can stop the robot
        world.scene.remove_box(i)
    world.scene.set_box_pose(0, -3.0, 3.0, 0.0)
    world.scene.set_robot_pose(3.5, 0.0, 0.0)  # facing the wall at x = 5
    return world


def test_velocity_command_runs_one_control_period_through_the_physics():
    world = _facing_wall_world()
    r = world.drive_velocity(0.25, 0.25)
    assert r.physics_steps == 100  # 0.2 s at dt 0.002
    x, y, th = r.pose
    assert th == pytest.approx(0.05, abs=1e-9)  # 0.25 rad/s for 0.2 s
    # velocity set once per period (reference): a straight 5 cm along the starting heading
    assert (x, y) == pytest.approx((3.55, 0.0), abs=1e-9) and r.odometry == pytest.approx(0.05, abs=1e-9)
    assert not r.collision and r.boxes_delivered == 0
    r2 = world.drive_velocity(0.25, 0.0, steer_each_step=True)
    assert r2.pose[:2] == pytest.approx((3.55 + 0.05 * math.cos(0.05), 0.05 * math.sin(0.05)), abs=1e-9)


def test_driving_into_a_wall_is_stopped_and_flagged():
    world = _facing_wall_world()
    rec = MotionRecorder()
    hits = [world.drive_velocity(0.6, 0.0, recorder=rec, steer_each_step=True).collision for _ in range(25)]
    assert any(hits)
    assert world.robot_pose[0] < 5.0 - 0.2  # the main body never passes the wall face
    assert len(rec) >= 3 and np.allclose(np.diff(np.array(rec.positions)[:3, 0]), 0.3, atol=0.002)


def test_velocity_command_rejects_bad_input_and_needs_a_reset():
    with pytest.raises(RuntimeError, match="reset"):
        BoxDeliveryWorld(CFG, seed=0).drive_velocity(0.1, 0.0)
    world = BoxDeliveryWorld(CFG, seed=0)
    world.reset()
    with pytest.raises(ValueError, match="finite"):
        world.drive_velocity(float("nan"), 0.0)


def test_two_restores_of_a_snapshot_replay_identically():
    world = BoxDeliveryWorld(CFG, seed=6)
    world.reset()
    for action in (4000, 5200, 300):
        world.step(action)
    snap = world.snapshot()
    a, b = BoxDeliveryWorld(CFG, seed=99), BoxDeliveryWorld(CFG, seed=98)
    obs_a, obs_b = a.restore(snap), b.restore(snap)
    assert np.array_equal(obs_a["observation"], obs_b["observation"])
    assert np.allclose(a.scene.box_poses(), world.scene.box_poses()) and np.allclose(a.robot_pose, world.robot_pose)
    assert a.scene.box_ids == world.scene.box_ids and a.boxes_total == world.boxes_total
    ra, rb = a.step(7000), b.step(7000)
    assert ra.reward == rb.reward and np.array_equal(a.scene.box_poses(), b.scene.box_poses())

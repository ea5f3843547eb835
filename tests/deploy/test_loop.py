"""The deployment loop: the chosen path is the simulator's, a short headless trial runs, safety stops stop."""

import numpy as np
import pytest
import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from herd.deploy.loop import DeployLoop, SafetySettings, mirror_for
from herd.deploy.scene import Room, Scene
from herd.deploy.sim_robot import HarnessSettings, SimRobot
from herd.deploy.tracker import TrackerSettings
from herd.envs.factory import resolve_env_config
from herd.evaluation.shipped import HERD, REPO, SAM
from herd.policies.binding import bind_env
from herd.policies.registry import load_policy, make_env_for

pytestmark = pytest.mark.skipif(not (REPO / SAM.source / "state.pt").is_file(), reason="needs the shipped checkpoints")


@pytest.fixture(scope="module")
def sam():
    return load_policy(REPO / SAM.source)


@pytest.mark.parametrize("shipped", [SAM, HERD], ids=["sam", "herd"])
def test_the_chosen_path_is_the_one_the_simulator_follows(shipped, monkeypatch) -> None:
    monkeypatch.chdir(REPO)  # HeRD's config names its diffusion checkpoint relative to the repository
    sim_policy, deploy_policy = load_policy(REPO / shipped.source), load_policy(REPO / shipped.source)
    env = make_env_for(sim_policy, layout="small_empty", seed=3)
    bind_env(sim_policy.module, env)
    td = env.reset()
    mirror = mirror_for(deploy_policy, Room.named("small_empty"))
    kinds = set()
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        for step in range(4):
            world = env.world
            scene = Scene(0.0, world.robot_pose, dict(zip(world.scene.box_ids, world.scene.box_poses(), strict=True)))
            mine = mirror.policy_input(mirror.sync(scene), first=step == 0)
            chosen = mirror.chosen_path(deploy_policy.module(mine))
            td["is_init"] = torch.tensor([step == 0])
            td = env.step(sim_policy.module(td))
            np.testing.assert_array_equal(chosen.points, env._last_path, err_msg=f"step {step}")
            kinds.add(chosen.kind)
            td = td["next"]
    assert kinds <= ({"shortest"} if shipped is SAM else {"push", "diffusion"})


def test_a_short_headless_trial_counts_what_the_simulator_delivers(sam) -> None:
    world_cfg, _, _ = resolve_env_config(sam.config, layout="small_empty")
    tracker = TrackerSettings.from_controller(world_cfg.controller)
    settings = HarnessSettings(pose_noise_m=0.003, pose_noise_deg=0.3, latency_s=0.1, box_wall_friction=2.0)
    robot = SimRobot(world_cfg, 0, tracker.period, settings)
    start = robot.world.robot_pose.copy()
    res = DeployLoop(sam, Room.named("small_empty"), tracker).run(robot, 30.0)
    assert res.stop_reason == "time" and res.seconds == pytest.approx(30.0, abs=0.2)
    assert res.decisions >= 1 and res.kinds.keys() == {"shortest"}
    assert np.hypot(*(robot.world.robot_pose[:2] - start[:2])) > 0.5  # it drove
    assert res.boxes == robot.boxes_total and res.stale_stops == 0


class ScriptedRobot:
    """A Robot whose poses are given by a function of time; records the velocities it is sent."""

    def __init__(self, poses) -> None:
        self.poses, self.t, self.sent = poses, 0.0, []

    def read_poses(self) -> Scene:
        return self.poses(self.t)

    def send_velocity(self, linear: float, angular: float) -> None:
        self.sent.append((self.t, linear, angular))

    def stop(self) -> None:
        self.sent.append((self.t, 0.0, 0.0))

    def now(self) -> float:
        return self.t

    def wait(self, seconds: float) -> None:
        self.t += seconds


BOXES = {1: np.array([-3.0, 0.0, 0.0]), 2: np.array([2.0, -1.0, 0.0])}


def test_stale_poses_stop_the_robot_and_end_the_trial(sam) -> None:
    def poses(t):  # fresh for 1 s, then the camera freezes: the last frame's time stays 1.0
        return Scene(min(t, 1.0), np.array([min(t, 1.0) * 0.1, 0.0, 0.0]), BOXES)

    robot = ScriptedRobot(poses)
    safety = SafetySettings(max_pose_age_s=0.5, stale_abort_s=2.0)
    res = DeployLoop(sam, Room.named("small_empty"), TrackerSettings(), safety).run(robot, 60.0)
    assert res.stop_reason == "stale_poses" and res.seconds == pytest.approx(1.5 + 2.0, abs=0.15)
    after = [(v, w) for t, v, w in robot.sent if t > 1.5 + 1e-9]
    assert after and all(v == 0.0 and w == 0.0 for v, w in after)


def test_an_unseen_robot_stops_and_leaving_the_room_or_the_operator_ends_the_trial(sam) -> None:
    room = Room.named("small_empty")
    unseen = ScriptedRobot(lambda t: Scene(t, None if t > 0.45 else np.zeros(3), BOXES))
    res = DeployLoop(sam, room, safety=SafetySettings(stale_abort_s=1.0)).run(unseen, 60.0)
    assert res.stop_reason == "stale_poses" and all(v == 0 and w == 0 for t, v, w in unseen.sent if t > 0.45)
    gone = ScriptedRobot(lambda t: Scene(t, np.array([0.0 if t < 0.3 else 5.5, 0.0, 0.0]), BOXES))
    res = DeployLoop(sam, room).run(gone, 60.0)
    assert res.stop_reason == "left_room" and gone.sent[-1][1:] == (0.0, 0.0)
    halted = ScriptedRobot(lambda t: Scene(t, np.zeros(3), BOXES))
    res = DeployLoop(sam, room).run(halted, 60.0, operator_stop=lambda: halted.t >= 0.5)
    assert res.stop_reason == "operator" and res.seconds == pytest.approx(0.5, abs=0.11)
    assert halted.sent[-1][1:] == (0.0, 0.0)

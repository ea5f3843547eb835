"""The ROS adapter end to end against a local rosbridge-protocol server: poses in, Twist on /cmd_vel out."""

import math
import threading
import time

import numpy as np
import pytest

pytest.importorskip("roslibpy")
pytest.importorskip("websockets")

from herd.deploy.loop import DeployLoop  # noqa: E402
from herd.deploy.ros import RosRobot, yaw_of  # noqa: E402
from herd.deploy.scene import Room  # noqa: E402
from herd.deploy.tracker import TrackerSettings  # noqa: E402
from herd.evaluation.shipped import REPO, SAM  # noqa: E402
from herd.policies.registry import load_policy  # noqa: E402
from tests.deploy.rosbridge_server import RosbridgeServer  # noqa: E402

BOXES = {0: (-3.0, 1.0, 0.0), 1: (2.0, -1.5, 0.4)}


def pose_msg(x: float, y: float, yaw: float) -> dict:
    q = {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)}
    return {"header": {"frame_id": "room"}, "pose": {"position": {"x": x, "y": y, "z": 0.0}, "orientation": q}}


class FakeRobotNode(threading.Thread):
    """Integrates the last /cmd_vel into a pose; publishes it and the boxes' at 20 Hz, as robot and camera would."""

    def __init__(self, server: RosbridgeServer, seconds: float) -> None:
        super().__init__(daemon=True)
        self.server, self.seconds, self.pose = server, seconds, np.array([-1.0, 0.0, 0.5])

    def run(self) -> None:
        end, dt = time.monotonic() + self.seconds, 0.05
        while time.monotonic() < end:
            cmds = self.server.messages("/cmd_vel")
            if cmds:
                v, w = cmds[-1]["linear"]["x"], cmds[-1]["angular"]["z"]
                self.pose += (v * math.cos(self.pose[2]) * dt, v * math.sin(self.pose[2]) * dt, w * dt)
            self.server.publish("/herd/robot_pose", pose_msg(*self.pose))
            for box, pose in BOXES.items():
                self.server.publish(f"/herd/box_{box}", pose_msg(*pose))
            time.sleep(dt)


def test_yaw_of_a_quaternion() -> None:
    for yaw in (-3.0, -0.5, 0.0, 1.2, 3.1):
        assert yaw_of(pose_msg(0, 0, yaw)["pose"]["orientation"]) == pytest.approx(yaw)


@pytest.mark.skipif(not (REPO / SAM.source / "state.pt").is_file(), reason="needs the shipped checkpoints")
def test_a_trial_over_rosbridge_reads_poses_and_sends_twists_within_the_limits() -> None:
    with RosbridgeServer(lifetime_s=60) as server:
        robot = RosRobot("127.0.0.1", server.port, BOXES)
        try:
            assert server.subscribed.wait(5)
            node = FakeRobotNode(server, seconds=20)
            node.start()
            deadline = time.monotonic() + 5
            while robot.read_poses().robot is None or len(robot.read_poses().boxes) < len(BOXES):
                assert time.monotonic() < deadline, "no poses arrived over rosbridge"
                time.sleep(0.05)
            scene = robot.read_poses()
            np.testing.assert_allclose(scene.boxes[1], BOXES[1], atol=1e-9)
            loop = DeployLoop(load_policy(REPO / SAM.source), Room.named("small_empty"), TrackerSettings())
            res = loop.run(robot, 4.0)
        finally:
            robot.close()
        assert res.decisions >= 1 and res.stop_reason == "time"
        time.sleep(0.3)
        cmds = server.messages("/cmd_vel")
        assert len(cmds) >= 10
        assert all(abs(c["linear"]["x"]) <= 0.22 and abs(c["angular"]["z"]) <= 2.84 for c in cmds)
        assert any(c["linear"]["x"] > 0 or c["angular"]["z"] != 0 for c in cmds)
        assert cmds[-1]["linear"]["x"] == 0.0 and cmds[-1]["angular"]["z"] == 0.0  # stopped at the end

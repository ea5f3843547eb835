"""A Robot over ROS through rosbridge (roslibpy, the `deploy` extra): poses in, geometry_msgs/Twist out.

Works with ROS 1 and ROS 2 alike, since rosbridge speaks the same JSON protocol for both. In: the robot's
pose as geometry_msgs/PoseStamped on `robot_topic`, each box's on `box_topic` with its id ("/herd/box_3"),
all in the room frame (metres, yaw from the quaternion), e.g. from an AprilTag node and a static
transform. Out: geometry_msgs/Twist on `/cmd_vel` (linear.x, angular.z). A pose's age counts from its
arrival here, so the transport's latency is not in it. Tested against a local rosbridge-protocol server
only; it has not met a real robot.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Iterable
from typing import Any

from herd.deploy.robot import WallClock
from herd.deploy.scene import Scene


def yaw_of(q: dict[str, float]) -> float:
    """Heading (rad) of a geometry_msgs/Quaternion about +z."""
    x, y, z, w = (float(q.get(k, 0.0)) for k in ("x", "y", "z", "w"))
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def pose_of(msg: dict[str, Any]) -> tuple[float, float, float]:
    """(x, y, yaw) of a geometry_msgs/PoseStamped message."""
    pose = msg["pose"]
    return float(pose["position"]["x"]), float(pose["position"]["y"]), yaw_of(pose["orientation"])


def twist(linear: float, angular: float) -> dict[str, dict[str, float]]:
    return {"linear": {"x": float(linear), "y": 0.0, "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": float(angular)}}


class RosRobot:
    """The Robot interface over a rosbridge websocket; `close()` stops the robot and disconnects."""

    def __init__(
        self,
        host: str,
        port: int,
        box_ids: Iterable[int],
        cmd_topic: str = "/cmd_vel",
        robot_topic: str = "/herd/robot_pose",
        box_topic: str = "/herd/box_{id}",
        connect_timeout_s: float = 10.0,
    ) -> None:
        try:
            import roslibpy
        except ImportError as err:
            raise ImportError("the ROS transport needs roslibpy: pip install 'herd[deploy]'") from err
        self.clock = WallClock()
        self._lock = threading.Lock()
        self._robot: tuple[float, float, float] | None = None
        self._robot_time: float | None = None
        self._boxes: dict[int, tuple[tuple[float, float, float], float]] = {}
        self.client = roslibpy.Ros(host=host, port=port)
        self.client.run(timeout=connect_timeout_s)
        if not self.client.is_connected:
            raise ConnectionError(f"no rosbridge at ws://{host}:{port}")
        self._cmd = roslibpy.Topic(self.client, cmd_topic, "geometry_msgs/Twist")
        self._cmd.advertise()
        self._topics = [roslibpy.Topic(self.client, robot_topic, "geometry_msgs/PoseStamped")]
        self._topics[0].subscribe(self._on_robot)
        for box in box_ids:
            topic = roslibpy.Topic(self.client, box_topic.format(id=int(box)), "geometry_msgs/PoseStamped")
            topic.subscribe(lambda msg, box=int(box): self._on_box(box, msg))
            self._topics.append(topic)
        self._message = roslibpy.Message

    def _on_robot(self, msg: dict[str, Any]) -> None:
        with self._lock:
            self._robot, self._robot_time = pose_of(msg), self.clock.now()

    def _on_box(self, box: int, msg: dict[str, Any]) -> None:
        with self._lock:
            self._boxes[box] = (pose_of(msg), self.clock.now())

    def read_poses(self) -> Scene:
        now = self.clock.now()
        with self._lock:
            robot, robot_time, boxes = self._robot, self._robot_time, dict(self._boxes)
        return Scene(
            time=now,
            robot=None if robot is None else list(robot),
            boxes={k: list(p) for k, (p, _) in boxes.items()},
            robot_age=math.inf if robot_time is None else now - robot_time,
            box_ages={k: now - t for k, (_, t) in boxes.items()},
        )

    def send_velocity(self, linear: float, angular: float) -> None:
        self._cmd.publish(self._message(twist(linear, angular)))

    def stop(self) -> None:
        self.send_velocity(0.0, 0.0)

    def now(self) -> float:
        return self.clock.now()

    def wait(self, seconds: float) -> None:
        self.clock.wait(seconds)

    def close(self) -> None:
        """Stop the robot, then unsubscribe and disconnect (the twisted reactor stays up for a next client)."""
        if self.client.is_connected:
            self.stop()
            for topic in self._topics:
                topic.unsubscribe()
            self._cmd.unadvertise()
            self.client.close()

"""The sim-to-real harness: herd's world as the robot, driven by velocity commands and seen through a pose source.

The world moves only by `drive_velocity` (a differential drive: the velocity re-aimed along the heading
at every physics step), one control period per call, so the deployment loop drives it as it would a
TurtleBot3. Poses reach the loop with Gaussian noise and a latency (fast mode), or from rendered camera
frames through the camera pipeline (`frames=` a callable, herd.deploy.synthetic.CameraPoseSource). Friction is a named
setting: `box_wall_friction` is the friction coefficient of box-wall (and robot-wall) contacts (the
simulator's 1.0), `box_floor_friction` the Coulomb coefficient of each box on the floor (the simulator has
none), applied through pivot and gear joints to the static body. A delivered box stays in the
receptacle where it was delivered (the simulator removes it; a lab's camera still sees it there).
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from dataclasses import dataclass

import numpy as np
import pymunk

from herd.deploy.scene import PoseMemory, Scene
from herd.world import BoxDeliveryWorld, WorldConfig
from herd.world.clearance import pack_polygons, static_distance
from herd.world.controller import CONTACT_MARGIN, STATIC_MARGIN
from herd.world.physics import BOX_BOUND, ROBOT_BOUND, STATIC_TYPE

GRAVITY = 9.81  # m/s^2, for the floor friction's normal force


@dataclass(frozen=True)
class HarnessSettings:
    box_wall_friction: float = 1.0  # the simulator's
    box_floor_friction: float = 0.0  # the simulator's (none)
    pose_noise_m: float = 0.0  # standard deviation of each measured x and y
    pose_noise_deg: float = 0.0  # standard deviation of each measured heading
    latency_s: float = 0.0  # poses reach the loop this long after capture

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"harness {f.name} must be a non-negative number, got {value!r}")


class _LastPoses:
    """A drive_velocity recorder that keeps the box poses of the period's last physics step (before delivery)."""

    def __init__(self, steps: int) -> None:
        self.steps, self.count, self.poses = steps, 0, None

    def start(self, xy: np.ndarray) -> None:
        self.count = 0

    def observe(self, world: BoxDeliveryWorld) -> bool:
        self.count += 1
        if self.count == self.steps:
            self.poses = dict(zip(world.scene.box_ids, world.scene.box_poses(), strict=True))
        return False


class SimRobot:
    """A Robot (herd.deploy.robot) made of a BoxDeliveryWorld room; `period` is the loop's control period (s).

    The room is `herd.evaluate`'s episode `episode` of `seed`: its first reset is skipped, as there.
    """

    def __init__(
        self,
        world_config: WorldConfig,
        seed: int,
        period: float,
        settings: HarnessSettings | None = None,
        noise_seed: int = 0,
        episode: int = 0,
        frames=None,
    ) -> None:
        controller = dataclasses.replace(world_config.controller, control_dt=period)
        self.world = BoxDeliveryWorld(dataclasses.replace(world_config, controller=controller))
        self.settings = settings or HarnessSettings()
        self.period = period
        self.world.reset(seed)
        for _ in range(episode + 1):  # the evaluation protocol's rooms: episode k is reset k + 2 of the stream
            self.world.reset()
        self._apply_friction()
        self.rng = np.random.default_rng(noise_seed)
        self.frames = frames  # None: poses with noise; else frames(self, rng) -> Scene (synthetic.CameraPoseSource)
        self.time = 0.0
        self.linear = self.angular = 0.0
        self.delivered: dict[int, np.ndarray] = {}  # id -> pose where it was delivered
        self.odometry = 0.0
        self.memory = PoseMemory()
        self._steps = max(1, round(period / self.world.config.physics.dt))
        self._statics = pack_polygons(self.world.layout.static_polygons)
        self.free_periods = 0  # control periods integrated without pymunk (nothing within reach)
        self._history: deque[tuple[float, Scene]] = deque()
        self._capture()

    @property
    def boxes_total(self) -> int:
        return self.world.boxes_total

    def _apply_friction(self) -> None:
        s, scene = self.settings, self.world.scene
        for shape in scene.space.shapes:
            if shape.collision_type == STATIC_TYPE:
                shape.friction = s.box_wall_friction  # pymunk multiplies it by the box's (and robot's) 1.0
        if s.box_floor_friction > 0:
            static = scene.space.static_body
            for body in scene.boxes:
                force = s.box_floor_friction * body.mass * GRAVITY
                pivot = pymunk.PivotJoint(static, body, (0, 0), (0, 0))
                gear = pymunk.GearJoint(static, body, 0.0, 1.0)
                pivot.max_bias, pivot.max_force = 0.0, force
                gear.max_bias, gear.max_force = 0.0, force * 0.22  # torque: about half a box's size as arm
                scene.space.add(pivot, gear)

    def truth(self) -> tuple[np.ndarray, dict[int, np.ndarray]]:
        """The true robot pose and every box's (delivered ones where they were delivered), by id."""
        scene = self.world.scene
        boxes = {int(i): p for i, p in zip(scene.box_ids, scene.box_poses(), strict=True)}
        boxes.update(self.delivered)
        return self.world.robot_pose, boxes

    def _capture(self) -> None:
        """What the pose source captures now, kept until its latency has passed."""
        if self.frames is not None:
            scene = self.frames(self, self.rng)
        else:
            s = self.settings
            robot, boxes = self.truth()
            noise = np.array([s.pose_noise_m, s.pose_noise_m, math.radians(s.pose_noise_deg)])
            measured = {k: p + self.rng.normal(0, 1, 3) * noise for k, p in boxes.items()}
            robot = robot + self.rng.normal(0, 1, 3) * noise
            robot[2] = (robot[2] + math.pi) % (2 * math.pi) - math.pi
            scene = self.memory.update(self.time, robot, measured)
        self._history.append((self.time, scene))

    # --- the Robot interface ---------------------------------------------------------------------
    def read_poses(self) -> Scene:
        """The newest capture at least `latency_s` old (the first capture until then)."""
        ready = self.time - self.settings.latency_s + 1e-9
        while len(self._history) > 1 and self._history[1][0] <= ready:
            self._history.popleft()
        return self._history[0][1]

    def send_velocity(self, linear: float, angular: float) -> None:
        self.linear, self.angular = float(linear), float(angular)

    def stop(self) -> None:
        self.linear = self.angular = 0.0

    def now(self) -> float:
        return self.time

    def wait(self, seconds: float) -> None:
        """Drive the last command for `seconds` (whole control periods), capturing poses after each."""
        for _ in range(max(1, round(seconds / self.period))):
            if self.world.num_boxes_left and self._free():
                self.free_periods += 1
            elif self.world.num_boxes_left:
                last = _LastPoses(self._steps)
                res = self.world.drive_velocity(self.linear, self.angular, recorder=last, steer_each_step=True)
                self.odometry += res.odometry
                gone = set(last.poses or {}) - set(self.world.scene.box_ids)
                self.delivered.update({int(i): last.poses[i] for i in gone})
            self.time += self.period
            self._capture()

    def _free(self) -> bool:
        """Integrate the period without pymunk when the robot cannot reach a box or a wall within it.

        The same argument as the world's free motion: boxes are quasi-static, so a period in which the
        robot's bounding disc, grown by its sweep, stays clear of everything moves only the robot; it moves
        as pymunk's kinematic update would (velocity re-aimed along the heading before each physics step).
        """
        x, y, th = self.world.robot_pose
        dt, n = self.world.config.physics.dt, self._steps
        sweep = (abs(self.linear) + abs(self.angular) * ROBOT_BOUND) * dt * n
        if static_distance(x, y, self._statics) <= ROBOT_BOUND + sweep + STATIC_MARGIN:
            return False
        centres = self.world.scene.box_centers()
        reach = ROBOT_BOUND + BOX_BOUND + sweep + CONTACT_MARGIN
        if len(centres) and np.min(np.hypot(centres[:, 0] - x, centres[:, 1] - y)) <= reach:
            return False
        headings = th + self.angular * dt * np.arange(n)
        x += self.linear * dt * float(np.sum(np.cos(headings)))
        y += self.linear * dt * float(np.sum(np.sin(headings)))
        self.world.scene.set_robot_pose(x, y, th + self.angular * dt * n)
        self.odometry += abs(self.linear) * dt * n
        return True

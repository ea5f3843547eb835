"""One trial on a robot: poses -> mirror -> the policy's chosen path -> tracked velocity commands, with safety stops.

Every control tick reads fresh poses. With no path to follow, the robot stops, the scene is mirrored and
the policy chooses the next path, exactly as in simulation. Safety: a robot pose older than
`max_pose_age_s` (or not seen) stops the robot until poses are fresh again, and ends the trial after
`stale_abort_s`; a robot leaving the room, or the operator's stop, ends it at once. Boxes count as
delivered when their poses lie inside the receptacle (the simulator's rule), on the robot's clock.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from herd.deploy.mirror import ChosenPath, MirrorEnv
from herd.deploy.robot import Robot
from herd.deploy.scene import Room, Scene
from herd.deploy.tracker import PathTracker, TrackerSettings
from herd.envs.factory import resolve_env_config
from herd.policies.binding import bind_env, required_low_level
from herd.policies.registry import LoadedPolicy


@dataclass(frozen=True)
class SafetySettings:
    max_pose_age_s: float = 0.5  # older robot poses stop the robot
    stale_abort_s: float = 10.0  # stale this long: the trial ends
    room_margin_m: float = 0.1  # the robot's centre this far outside the walls: the trial ends

    def __post_init__(self) -> None:
        for name in ("max_pose_age_s", "stale_abort_s", "room_margin_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"safety {name} must be a non-negative number, got {value!r}")


@dataclass
class TrialResult:
    boxes: int  # delivered within the trial, counted from poses
    boxes_in_room: int  # boxes seen at the start
    seconds: float  # robot time the trial ran
    stop_reason: str  # time | all_delivered | operator | left_room | stale_poses
    decisions: int
    kinds: dict[str, int] = field(default_factory=dict)  # chosen paths per low level (push, diffusion, ...)
    deliveries: list[float] = field(default_factory=list)  # robot time (s from the start) of each delivery
    stale_stops: int = 0  # ticks the robot was stopped for stale or missing poses


def mirror_for(policy: LoadedPolicy, room: Room) -> MirrorEnv:
    """The mirror env the policy acts in: its checkpoint's world config and the low level its modules need."""
    need = required_low_level(policy.module)
    world_cfg, options, _ = resolve_env_config(policy.config, **({"low_level": need} if need else {}))
    mirror = MirrorEnv(room, world_cfg, low_level=options.get("low_level", "spfa"))
    bind_env(policy.module, mirror)
    return mirror


class DeployLoop:
    """Runs trials of one policy in one room; `on_tick(robot, time)` sees each control tick (frames, logs)."""

    def __init__(
        self,
        policy: LoadedPolicy,
        room: Room,
        tracker: TrackerSettings | None = None,
        safety: SafetySettings | None = None,
    ) -> None:
        self.policy, self.room = policy, room
        self.tracker = tracker or TrackerSettings()
        self.safety = safety or SafetySettings()

    def run(
        self,
        robot: Robot,
        t_max_s: float,
        operator_stop: Callable[[], bool] | None = None,
        on_tick: Callable[[Robot, float], None] | None = None,
    ) -> TrialResult:
        if not (math.isfinite(t_max_s) and t_max_s > 0):
            raise ValueError(f"t_max_s must be a positive number of seconds, got {t_max_s!r}")
        mirror = mirror_for(self.policy, self.room)
        period, safety = self.tracker.period, self.safety
        start = robot.now()
        first = robot.read_poses()
        if first.robot is None:
            robot.stop()
            raise RuntimeError("the robot is not seen at the start of the trial")
        total = len(first.boxes)
        result = TrialResult(0, total, 0.0, "time", 0)
        counted: set[int] = set()
        tracker: PathTracker | None = None
        stale_since: float | None = None
        while True:
            now = robot.now()
            result.seconds = now - start
            if result.seconds >= t_max_s:
                break
            if operator_stop is not None and operator_stop():
                result.stop_reason = "operator"
                break
            scene = robot.read_poses()
            if scene.robot is None or now - scene.time + scene.robot_age > safety.max_pose_age_s:
                robot.stop()  # the robot must not drive on a pose it no longer has
                result.stale_stops += 1
                stale_since = now if stale_since is None else stale_since
                if now - stale_since >= safety.stale_abort_s:
                    result.stop_reason = "stale_poses"
                    break
                robot.wait(period)
                continue
            stale_since = None
            if not self.room.inside(scene.robot[:2], safety.room_margin_m):
                result.stop_reason = "left_room"
                break
            for marker, pose in scene.boxes.items():
                if marker not in counted and self.room.delivered(pose):
                    counted.add(marker)
                    result.deliveries.append(now - start)
            result.boxes = len(counted)
            if total and len(counted) == total:
                result.stop_reason = "all_delivered"
                break
            command = tracker.command(scene.robot, now) if tracker is not None else None
            if command is None:
                robot.stop()
                chosen = self._decide(mirror, scene, first=result.decisions == 0)
                result.decisions += 1
                result.kinds[chosen.kind] = result.kinds.get(chosen.kind, 0) + 1
                tracker = PathTracker(self.tracker, chosen.points, chosen.headings, now)
                command = tracker.command(scene.robot, now)
            if command is None:  # a path already reached: stand still for this tick
                robot.stop()
            else:
                robot.send_velocity(*command)
            if on_tick is not None:
                on_tick(robot, now - start)
            robot.wait(period)
        robot.stop()
        return result

    def _decide(self, mirror: MirrorEnv, scene: Scene, first: bool) -> ChosenPath:
        obs = mirror.sync(scene)
        td = mirror.policy_input(obs, first)
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            td = self.policy.module(td)
        return mirror.chosen_path(td)

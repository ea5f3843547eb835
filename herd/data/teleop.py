"""Teleoperated demonstrations (`python -m herd.collect demonstrator=teleop`), as the paper collected them.

Reference §11: a person drives the robot to the Q policy's goal with velocity keys, one control period
(0.2 s of physics) per loop tick, the loop capped at 15 Hz, and the robot is recorded every 0.3 m. Keys:

    w  forward 0.25 m/s      t  stop moving forward     a / d  turn left / right 0.25 rad/s
    z / c  fine turn 0.125 rad/s    r  stop turning     e  stop all
    q  end the demo          Backspace  discard it     Space  new goal behind the robot (pixel 8975)
    m  mouse mode / keys     Enter  drive the drawn path     Esc or closing the window  stop collecting

In mouse mode (a click also enters it) the user draws the path: click or drag to add points, right-click
to take the last one back, Backspace to clear them, Enter to drive them through the world's path
follower (`world.step(path=...)`, recorded the same way). A driving key goes back to keyboard mode.

The loop is split so it can be tested headless: `TeleopSession` is the state machine (commands in, world
driven, a `Drive` out) with no pygame in it; `commands_from_event` turns pygame events into commands;
`TeleopDemonstrator` runs the window loop over an injectable event source; drawing is in
`herd.data.teleop_view`. pygame is the optional extra `teleop`.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np

from herd.data.recording import RECORD_SPACING, Drive
from herd.data.teleop_view import TeleopView, require_pygame
from herd.world.recorder import MotionRecorder

if TYPE_CHECKING:
    from herd.world.world import BoxDeliveryWorld

BEHIND_ACTION = 95 * 94 + 45  # 8975: row 93, col 47 of the local map, about 4.7 m behind the robot (reference)
MODES = ("keys", "mouse")

# key name -> command (reference §11 plus the mouse-mode keys)
KEY_COMMANDS = {
    "w": "forward",
    "t": "stop_linear",
    "a": "left",
    "d": "right",
    "z": "fine_left",
    "c": "fine_right",
    "r": "stop_turn",
    "e": "stop",
    "q": "end",
    "backspace": "discard",
    "space": "next_goal",
    "return": "execute",
    "m": "mode",
    "escape": "close",
}
DRIVING = ("forward", "stop_linear", "left", "right", "fine_left", "fine_right", "stop_turn", "stop")


class TeleopClosed(KeyboardInterrupt):
    """The user closed the window (or pressed Esc): `herd.collect` stops as on Ctrl-C, keeping what it stored."""


@dataclass(frozen=True)
class TeleopSettings:
    """The teleoperation knobs (recorded in each demonstration's metadata); defaults are the reference's."""

    forward_speed: float = 0.25  # m/s for `w` (reference 0.01 * 25)
    turn_speed: float = 0.25  # rad/s for `a` / `d`
    fine_turn_speed: float = 0.125  # rad/s for `z` / `c`
    fps: float = 15.0  # loop cap in ticks per second (0: uncapped, for tests); one tick = one control period
    reach: float = 0.6  # m: the goal is reached within this distance
    end_at_goal: bool = True  # end the demo when the robot arrives within reach (not if it starts there)
    record_spacing: float = RECORD_SPACING  # m of robot motion between recorded points
    draw_spacing: float = 0.25  # m between the points a mouse drag adds
    mode: str = "keys"  # input mode a drive starts in: keys | mouse
    steer_each_step: bool = False  # re-aim the velocity along the heading every physics step (reference: no)
    next_goal_action: int = BEHIND_ACTION  # the spatial action Space turns into the new goal
    zoom: float = 1.5  # window pixels per rendered pixel (the frame is 40 px/m)
    overhead: bool = False  # also record the overhead channel at each point (the dataset's option)

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type == "float" and not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise ValueError(f"teleop setting {f.name} must be a finite number >= 0, got {value!r}")
        for name in ("reach", "record_spacing", "draw_spacing", "zoom"):
            if getattr(self, name) <= 0:
                raise ValueError(f"teleop setting {name} must be positive, got {getattr(self, name)!r}")
        if not 0 <= self.next_goal_action < 96 * 96:
            raise ValueError(f"teleop setting next_goal_action must be in 0..9215, got {self.next_goal_action!r}")
        if self.mode not in MODES:
            raise ValueError(f"teleop setting mode must be one of {MODES}, got {self.mode!r}")


@dataclass(frozen=True)
class Command:
    """One user intent: a KEY_COMMANDS value, or point / drag / undo_point with a world point."""

    name: str
    xy: tuple[float, float] | None = None


class TeleopSession:
    """One drive to one goal under user commands: the loop's state machine, free of pygame.

    `apply(command)` changes the velocity, the mode, the drawn path or the goal (or drives the drawn
    path); `tick()` runs one control period at the current velocity in keyboard mode; once `done`,
    `result()` is the recorded Drive (None when discarded): a point every record_spacing m, then the goal.
    """

    def __init__(self, world: BoxDeliveryWorld, goal: np.ndarray, settings: TeleopSettings | None = None) -> None:
        self.world = world
        self.cfg = settings or TeleopSettings()
        self.goal = self._check_goal(goal)
        self.mode = self.cfg.mode
        self.linear = self.angular = 0.0
        self.drawn: list[np.ndarray] = []  # mouse-mode points, world frame
        self.outcome: str | None = None  # ended | reached | discarded | episode_over
        self.recorder = MotionRecorder(self.cfg.record_spacing, overhead=self.cfg.overhead)
        self._armed = not self.within_reach()  # a drive starting at its goal waits for the user
        self.info: dict[str, Any] = {
            "ticks": 0,
            "paths": 0,
            "odometry": 0.0,
            "collision": False,
            "boxes_delivered": 0,
            "goal_changes": 0,
        }

    @staticmethod
    def _check_goal(goal: np.ndarray) -> np.ndarray:
        goal = np.asarray(goal, dtype=np.float64).reshape(2)
        if not np.all(np.isfinite(goal)):
            raise ValueError(f"goal must be a finite (x, y) point, got {goal!r}")
        return goal

    @property
    def done(self) -> bool:
        return self.outcome is not None

    def distance_to_goal(self) -> float:
        xy = self.world.robot_pose[:2]
        return float(math.hypot(xy[0] - self.goal[0], xy[1] - self.goal[1]))

    def within_reach(self) -> bool:
        return self.distance_to_goal() < self.cfg.reach

    # --- commands -----------------------------------------------------------------------------
    def apply(self, command: Command) -> None:
        """Act on one command (ignored once the drive is over)."""
        if self.done:
            return
        name = command.name
        if name in DRIVING:
            self._set_mode("keys")
            self._velocity(name)
        elif name == "end":
            self.outcome = "ended"
        elif name == "discard":
            if self.mode == "mouse" and self.drawn:
                self.drawn.clear()
            else:
                self.outcome = "discarded"
        elif name == "next_goal":
            self.new_goal(self.world.goal_from_action(self.cfg.next_goal_action))
        elif name == "mode":
            self._set_mode("keys" if self.mode == "mouse" else "mouse")
        elif name in ("point", "drag"):
            self._set_mode("mouse")
            self._add_point(np.asarray(command.xy, dtype=np.float64), drag=name == "drag")
        elif name == "undo_point":
            if self.drawn:
                self.drawn.pop()
        elif name == "execute":
            self.execute_path()
        elif name != "close":  # close is the window loop's (TeleopDemonstrator)
            raise ValueError(f"unknown teleop command {name!r}")

    def _velocity(self, name: str) -> None:
        v, w, fine = self.cfg.forward_speed, self.cfg.turn_speed, self.cfg.fine_turn_speed
        linear, angular = {
            "forward": (v, None),
            "stop_linear": (0.0, None),
            "left": (None, w),
            "right": (None, -w),
            "fine_left": (None, fine),
            "fine_right": (None, -fine),
            "stop_turn": (None, 0.0),
            "stop": (0.0, 0.0),
        }[name]
        self.linear = self.linear if linear is None else linear
        self.angular = self.angular if angular is None else angular

    def _set_mode(self, mode: str) -> None:
        if mode == self.mode:
            return
        self.mode = mode
        self.linear = self.angular = 0.0  # a mode change never leaves the robot moving
        self.drawn.clear()

    def _add_point(self, xy: np.ndarray, drag: bool) -> None:
        half = np.array([self.world.layout.room_length, self.world.layout.room_width]) / 2
        xy = np.clip(xy, -half, half)
        last = self.drawn[-1] if self.drawn else self.world.robot_pose[:2]
        gap = math.hypot(*(xy - last))
        if gap >= (self.cfg.draw_spacing if drag else 0.05):  # a click on the last point adds nothing
            self.drawn.append(xy)

    def new_goal(self, goal: np.ndarray) -> None:
        """Drive to `goal` instead (Space): the points so far were recorded for the old goal, so drop them."""
        self.goal = self._check_goal(goal)
        self.recorder = MotionRecorder(self.cfg.record_spacing, overhead=self.cfg.overhead)
        self._armed = not self.within_reach()
        self.info["goal_changes"] += 1

    # --- driving ------------------------------------------------------------------------------
    def tick(self) -> None:
        """One control period at the current velocity (keyboard mode; the mouse mode waits for Enter)."""
        if self.done or self.mode != "keys":
            return
        r = self.world.drive_velocity(
            self.linear, self.angular, recorder=self.recorder, steer_each_step=self.cfg.steer_each_step
        )
        self.info["ticks"] += 1
        self._account(r.odometry, r.collision, r.boxes_delivered, r.terminated)

    def execute_path(self) -> None:
        """Follow the drawn points from the robot through the world's controller, recording on the way."""
        if self.done or not self.drawn:
            return
        path = np.vstack([self.world.robot_pose[:2], *self.drawn])
        self.drawn.clear()
        r = self.world.step(path=path, recorder=self.recorder)
        self.info["paths"] += 1
        self._account(r.odometry, r.collision or r.collision_any, r.boxes_delivered, r.terminated or r.truncated)

    def _account(self, odometry: float, collision: bool, delivered: int, over: bool) -> None:
        self.info["odometry"] += float(odometry)
        self.info["collision"] |= bool(collision)
        self.info["boxes_delivered"] += int(delivered)
        inside = self.within_reach()
        if over:
            self.outcome = "episode_over"
        elif inside and self._armed and self.cfg.end_at_goal:
            self.outcome = "reached"
        self._armed |= not inside

    def result(self) -> Drive | None:
        """The recorded drive (the goal as its last point, with the state now), or None if discarded."""
        if not self.done:
            raise RuntimeError("the drive is still running: end it (q) or discard it (Backspace) first")
        if self.outcome == "discarded":
            return None
        rec, world = self.recorder, self.world
        overhead = np.stack([*rec.overhead, world.overhead_channel()]) if self.cfg.overhead else None
        reached = self.within_reach()
        return Drive(
            positions=np.array([*rec.positions, self.goal]),
            states=np.array([*rec.states, world.low_dim_state()]),
            goal=self.goal.copy(),
            overhead=overhead,
            reached=reached,
            info={**self.info, "reached": reached, "end": self.outcome},
        )


def commands_from_event(event: Any, to_world: Callable[[tuple[int, int]], np.ndarray | None]) -> list[Command]:
    """The commands of one pygame event; `to_world` maps a window pixel to the room (None: not on it)."""
    pg = require_pygame()
    if event.type == pg.QUIT:
        return [Command("close")]
    if event.type == pg.KEYDOWN:
        name = _key_names(pg).get(event.key)
        return [Command(KEY_COMMANDS[name])] if name in KEY_COMMANDS else []
    if event.type == pg.MOUSEBUTTONDOWN and event.button in (1, 3):
        if event.button == 3:
            return [Command("undo_point")]
        xy = to_world(event.pos)
        return [] if xy is None else [Command("point", (float(xy[0]), float(xy[1])))]
    if event.type == pg.MOUSEMOTION and getattr(event, "buttons", (0,))[0]:
        xy = to_world(event.pos)
        return [] if xy is None else [Command("drag", (float(xy[0]), float(xy[1])))]
    return []


def _key_names(pg: Any) -> dict[int, str]:
    """pygame key codes of the KEY_COMMANDS keys (the keypad's Enter is Enter too)."""
    names = {getattr(pg, f"K_{k}"): k for k in KEY_COMMANDS if len(k) == 1}
    names.update(
        {
            pg.K_BACKSPACE: "backspace",
            pg.K_SPACE: "space",
            pg.K_RETURN: "return",
            pg.K_KP_ENTER: "return",
            pg.K_ESCAPE: "escape",
        }
    )
    return names


class TeleopDemonstrator:
    """herd.collect's `teleop` demonstrator: a pygame window in which a person drives each demo.

    `events` is the event source polled once per tick (default `pygame.event.get`); tests inject a
    scripted one. Events left over when a drive ends go to the next drive, as typed.
    """

    def __init__(
        self,
        overhead: bool = False,
        events: Callable[[], Iterable[Any]] | None = None,
        **settings: Any,
    ) -> None:
        known = {f.name for f in fields(TeleopSettings)}
        unknown = sorted(set(settings) - known)
        if unknown:
            raise ValueError(f"unknown teleop setting(s) {unknown}; known: {sorted(known)}")
        self.config = TeleopSettings(overhead=overhead, **settings)
        self.settings: dict[str, Any] = asdict(self.config)
        self._pg = require_pygame()
        self.view = TeleopView(zoom=self.config.zoom)  # checks for a display now, before collect writes
        self._events = events if events is not None else self._pg.event.get
        self._pending: deque[Any] = deque()
        self._clock = self._pg.time.Clock()
        self.drives = 0

    def drive(self, world: BoxDeliveryWorld, goal: np.ndarray) -> Drive | None:
        """Let the user drive to `goal` in the window; the recorded Drive, or None when discarded."""
        session = TeleopSession(world, goal, self.config)
        self.drives += 1
        self.view.show(world, f"herd teleop: drive {self.drives}")
        self.view.draw(session)
        while not session.done:
            self._pending.extend(self._events())
            while self._pending and not session.done:
                for command in commands_from_event(self._pending.popleft(), self.view.to_world):
                    if command.name == "close":
                        self.close()
                        raise TeleopClosed("teleop window closed")
                    session.apply(command)
            session.tick()
            self.view.draw(session)
            if self.config.fps > 0:
                self._clock.tick(self.config.fps)
        return session.result()

    def close(self) -> None:
        """Close the window (a later drive opens it again)."""
        self.view.close()

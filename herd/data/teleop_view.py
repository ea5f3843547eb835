"""The teleoperation window: the room as `world.render()` draws it, the goal, the recorded points, a status line.

Drawing, and pygame itself (`require_pygame`: the optional extra `teleop`, or one TeleopUnavailable error); the
loop's logic is `herd.data.teleop.TeleopSession`. The window maps pixels to the room by the rendered
frame's own scale, so a mouse click lands where it is drawn whatever the room size.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from herd.world.render import MARGIN_M

if TYPE_CHECKING:
    from herd.world.recorder import MotionRecorder
    from herd.world.world import BoxDeliveryWorld

STATUS_HEIGHT = 44  # px below the room for the status lines
GOAL = (0, 0, 0)
POINT = (90, 20, 120)
TEXT = (20, 20, 20)
STATUS_BG = (245, 245, 235)
HELP = {
    "keys": "w fwd  t stop fwd  a/d turn  z/c fine  r stop turn  e stop  q end  Bksp discard  Space new goal  m mouse",
    "mouse": "click/drag: points  right-click: undo  Enter: drive  Bksp: clear (none: discard)  q end  m keys",
}
HEADLESS_DRIVERS = ("offscreen", "dummy")


class TeleopUnavailable(ImportError, ValueError):
    """pygame or a display is missing; a ValueError too, so `herd.collect` prints it as one error line."""


def require_pygame() -> Any:
    """Import pygame (the `teleop` extra) or raise one clear error naming the extra."""
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError as e:
        raise TeleopUnavailable(
            "demonstrator=teleop needs pygame, the optional extra `teleop`: pip install -e '.[teleop]'"
        ) from e
    return pygame


class DrivingSession(Protocol):
    """What the window draws of a drive (herd.data.teleop.TeleopSession is one)."""

    world: BoxDeliveryWorld
    cfg: Any  # the settings: the circle around the goal is their `reach` (m)
    goal: np.ndarray
    drawn: list[np.ndarray]  # mouse-mode points, world frame
    recorder: MotionRecorder
    mode: str
    linear: float
    angular: float

    def distance_to_goal(self) -> float: ...


class TeleopView:
    """A pygame window over the room; `to_world` / `to_screen` convert between its pixels and metres."""

    def __init__(self, zoom: float = 1.5) -> None:
        self.pg = require_pygame()
        self.zoom = float(zoom)
        try:
            self.pg.display.init()
        except self.pg.error as e:
            raise TeleopUnavailable(f"demonstrator=teleop needs a display, and pygame found none: {e}") from e
        driver = self.pg.display.get_driver()
        if driver in HEADLESS_DRIVERS and os.environ.get("SDL_VIDEODRIVER") != driver:
            self.pg.display.quit()
            raise TeleopUnavailable(
                f"demonstrator=teleop needs a display; pygame fell back to the {driver!r} video driver "
                "(no window would be shown). Run it on a desktop (SDL_VIDEODRIVER=dummy is for headless tests)"
            )
        self.pg.font.init()
        self.font = self.pg.font.Font(None, 18)
        self.screen: Any = None
        self.room = (0.0, 0.0)  # room length, width (m)
        self.scale = 1.0  # window px per m

    def show(self, world: BoxDeliveryWorld, title: str) -> None:
        """Open the window (or resize it to this room) and title it."""
        if not self.pg.display.get_init():
            self.pg.display.init()
        frame = world.render()
        self.room = (float(world.layout.room_length), float(world.layout.room_width))
        self.scale = frame.shape[1] / (self.room[0] + 2 * MARGIN_M) * self.zoom
        size = (round(frame.shape[1] * self.zoom), round(frame.shape[0] * self.zoom) + STATUS_HEIGHT)
        if self.screen is None or self.screen.get_size() != size:
            self.screen = self.pg.display.set_mode(size)
        self.pg.display.set_caption(title)

    def to_screen(self, xy: np.ndarray) -> tuple[int, int]:
        """Window pixel (u right, v down) of a room point."""
        u = (xy[0] + self.room[0] / 2 + MARGIN_M) * self.scale
        v = (self.room[1] / 2 + MARGIN_M - xy[1]) * self.scale
        return round(u), round(v)

    def to_world(self, pos: tuple[int, int]) -> np.ndarray | None:
        """Room point under a window pixel, or None on the status lines."""
        if self.screen is None or pos[1] >= self.screen.get_height() - STATUS_HEIGHT:
            return None
        x = pos[0] / self.scale - self.room[0] / 2 - MARGIN_M
        y = self.room[1] / 2 + MARGIN_M - pos[1] / self.scale
        return np.array([x, y])

    def draw(self, session: DrivingSession) -> None:
        """Draw the room, the drawn path, the recorded points, the goal and its reach, and the status."""
        pg, world, screen = self.pg, session.world, self.screen
        path = np.vstack([world.robot_pose[:2], *session.drawn]) if session.drawn else None
        frame = world.render(path=path)
        room = pg.image.frombytes(np.ascontiguousarray(frame).tobytes(), frame.shape[1::-1], "RGB")
        if self.zoom != 1.0:
            room = pg.transform.smoothscale(room, (screen.get_width(), screen.get_height() - STATUS_HEIGHT))
        screen.fill(STATUS_BG)
        screen.blit(room, (0, 0))
        for xy in session.recorder.positions:
            pg.draw.circle(screen, POINT, self.to_screen(xy), 3)
        goal = self.to_screen(session.goal)
        pg.draw.circle(screen, GOAL, goal, max(1, round(session.cfg.reach * self.scale)), 1)
        pg.draw.circle(screen, GOAL, goal, 6)
        status = (
            f"{session.mode}  v {session.linear:.3f} m/s  w {session.angular:+.3f} rad/s  "
            f"{len(session.recorder)} points  goal {session.distance_to_goal():.2f} m"
        )
        top = screen.get_height() - STATUS_HEIGHT
        screen.blit(self.font.render(status, True, TEXT), (6, top + 5))
        screen.blit(self.font.render(HELP[session.mode], True, TEXT), (6, top + 24))
        pg.display.flip()

    def close(self) -> None:
        """Close the window; `show` opens a new one."""
        if self.screen is not None:
            self.pg.display.quit()
            self.screen = None

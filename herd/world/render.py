"""Top-down RGB frames of the room and GIF/MP4 writers, for videos of evaluation episodes."""

from __future__ import annotations

from pathlib import Path
from types import TracebackType

import cv2
import numpy as np

MARGIN_M = 0.5  # shown beyond the room walls
_SHIFT = 4  # cv2 sub-pixel bits: vertices are drawn at 1/16 px precision
# RGB colours.
OBSTACLE = (70, 70, 70)
FLOOR = (225, 225, 225)
RECEPTACLE = (140, 210, 140)
BOX = (205, 130, 60)
BOX_EDGE = (120, 70, 25)
ROBOT = (40, 90, 220)
ROBOT_EDGE = (20, 40, 120)
PATH = (220, 30, 30)


def _polygon(poly: np.ndarray, what: str) -> np.ndarray:
    poly = np.asarray(poly, dtype=np.float64)
    if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 2 or not np.isfinite(poly).all():
        raise ValueError(f"{what} must be a finite (k, 2) array of metres, got shape {poly.shape}")
    return poly


def render_frame(
    room_length: float,
    room_width: float,
    static_polygons: list[np.ndarray],
    receptacle: np.ndarray,
    box_polygons: np.ndarray,
    robot_polygons: list[np.ndarray],
    path: np.ndarray | None = None,
    px_per_m: float = 40.0,
) -> np.ndarray:
    """uint8 (H, W, 3) RGB picture of the room, y up, with a small margin beyond the walls."""
    if not (room_length > 0 and room_width > 0 and px_per_m > 0):
        raise ValueError(f"room size and px_per_m must be positive, got {room_length}, {room_width}, {px_per_m}")
    height = int(round((room_width + 2 * MARGIN_M) * px_per_m))
    width = int(round((room_length + 2 * MARGIN_M) * px_per_m))
    origin = np.array([room_length / 2 + MARGIN_M, room_width / 2 + MARGIN_M])
    scale = px_per_m * (1 << _SHIFT)

    def to_img(xy: np.ndarray) -> np.ndarray:  # metres -> fixed-point (u, v), v down
        uv = (xy * (1.0, -1.0) + origin) * scale
        return np.round(uv).astype(np.int32)

    def fill(poly: np.ndarray, colour: tuple[int, int, int], edge: tuple[int, int, int] | None = None) -> None:
        pts = to_img(poly)
        cv2.fillPoly(img, [pts], colour, lineType=cv2.LINE_AA, shift=_SHIFT)
        if edge is not None:
            cv2.polylines(img, [pts], True, edge, 1, lineType=cv2.LINE_AA, shift=_SHIFT)

    img = np.empty((height, width, 3), dtype=np.uint8)
    img[:] = OBSTACLE
    hl, hw = room_length / 2, room_width / 2
    fill(np.array([(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw)]), FLOOR)
    for k, poly in enumerate(static_polygons):
        fill(_polygon(poly, f"static_polygons[{k}]"), OBSTACLE)
    fill(_polygon(receptacle, "receptacle"), RECEPTACLE)
    boxes = np.asarray(box_polygons, dtype=np.float64)
    if boxes.size and (boxes.ndim != 3 or boxes.shape[2] != 2):
        raise ValueError(f"box_polygons must have shape (n, k, 2), got {boxes.shape}")
    for k, poly in enumerate(boxes if boxes.size else ()):
        fill(_polygon(poly, f"box_polygons[{k}]"), BOX, BOX_EDGE)
    for k, poly in enumerate(robot_polygons):
        fill(_polygon(poly, f"robot_polygons[{k}]"), ROBOT, ROBOT_EDGE)
    if path is not None:
        path = np.asarray(path, dtype=np.float64)
        if path.ndim != 2 or path.shape[1] != 2 or not np.isfinite(path).all():
            raise ValueError(f"path must be a finite (m, 2) array of metres, got shape {path.shape}")
        pts = to_img(path)
        thick = max(1, int(round(px_per_m / 20)))
        if len(pts) > 1:
            cv2.polylines(img, [pts], False, PATH, thick, lineType=cv2.LINE_AA, shift=_SHIFT)
        for u, v in pts:
            cv2.circle(img, (int(u), int(v)), int(2.5 * thick) << _SHIFT, PATH, -1, cv2.LINE_AA, _SHIFT)
    return img


class VideoWriter:
    """Writes RGB frames to .gif (imageio/Pillow) or .mp4 (cv2.VideoWriter, mp4v), chosen by the suffix."""

    def __init__(self, path: str | Path, fps: int = 10) -> None:
        self.path = Path(path)
        self.kind = self.path.suffix.lower()
        if self.kind not in (".gif", ".mp4"):
            raise ValueError(f"video path must end in .gif or .mp4, got {str(path)!r}")
        if not (isinstance(fps, int | float) and fps > 0):
            raise ValueError(f"fps must be positive, got {fps!r}")
        self.fps = fps
        self._frames: list[np.ndarray] = []  # GIF: written at close
        self._cv: cv2.VideoWriter | None = None
        self._shape: tuple[int, ...] | None = None
        self._closed = False

    def append(self, frame: np.ndarray) -> None:
        """Add one uint8 (H, W, 3) RGB frame; every frame must have the first frame's size."""
        if self._closed:
            raise ValueError(f"VideoWriter for {self.path} is closed")
        frame = np.asarray(frame)
        if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
            raise ValueError(f"frame must be uint8 (H, W, 3), got {frame.dtype} {frame.shape}")
        if self._shape is None:
            self._shape = frame.shape
            self.path.parent.mkdir(parents=True, exist_ok=True)
            if self.kind == ".mp4":
                fourcc = cv2.VideoWriter_fourcc(*"mp4v")
                self._cv = cv2.VideoWriter(str(self.path), fourcc, float(self.fps), (frame.shape[1], frame.shape[0]))
                if not self._cv.isOpened():
                    raise ValueError(f"cv2 cannot open an mp4v writer for {self.path}")
        elif frame.shape != self._shape:
            raise ValueError(f"frame shape {frame.shape} differs from the first frame's {self._shape}")
        if self._cv is not None:
            self._cv.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
        else:
            self._frames.append(frame.copy())

    def close(self) -> None:
        """Finish the file (idempotent); a GIF is encoded here."""
        if self._closed:
            return
        self._closed = True
        if self._cv is not None:
            self._cv.release()
        elif self._frames:
            import imageio.v3 as iio

            iio.imwrite(self.path, np.stack(self._frames), duration=1000.0 / self.fps, loop=0)
            self._frames = []

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

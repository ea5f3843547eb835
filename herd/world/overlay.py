"""A strip above an episode frame with its step, boxes delivered and distance so far, for evaluation GIFs.

A GIF alone shows where the robot went but not how the episode scores; with the numbers on every frame a
reader can tie a video to its row of the table (boxes, the paper's chord distance, the driven odometry).
The strip sits above the room, so it covers none of it.
"""

from __future__ import annotations

import cv2
import numpy as np

STRIP_HEIGHT = 18  # px
FONT = cv2.FONT_HERSHEY_SIMPLEX
FONT_SCALE = 0.42
TEXT = (20, 20, 20)
BACKGROUND = (255, 255, 255)


def stats_text(step: int, boxes: int, total_boxes: int | None, distance: float, odometry: float | None) -> str:
    """ "step 37 | boxes 4/10 | distance 52.3 m | odometry 60.1 m" (the parts given)."""
    parts = [f"step {step}", f"boxes {boxes}" + (f"/{total_boxes}" if total_boxes is not None else "")]
    parts.append(f"distance {distance:.1f} m")
    if odometry is not None:
        parts.append(f"odometry {odometry:.1f} m")
    return " | ".join(parts)


def with_stats(
    frame: np.ndarray,
    step: int,
    boxes: int,
    distance: float,
    total_boxes: int | None = None,
    odometry: float | None = None,
) -> np.ndarray:
    """A new uint8 (STRIP_HEIGHT + H, W, 3) frame: the episode's numbers so far in a strip above `frame`;
    the text shrinks to fit a narrow frame."""
    frame = np.asarray(frame)
    if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
        raise ValueError(f"frame must be uint8 (H, W, 3), got {frame.dtype} {frame.shape}")
    if step < 0 or boxes < 0 or not np.isfinite(distance):
        raise ValueError(f"step and boxes must be >= 0 and distance finite, got {step}, {boxes}, {distance}")
    text = stats_text(step, boxes, total_boxes, distance, odometry)
    width = frame.shape[1]
    scale = FONT_SCALE
    while scale > 0.1 and cv2.getTextSize(text, FONT, scale, 1)[0][0] > width - 6:  # Hershey sizes: not linear
        scale *= 0.9
    out = np.empty((STRIP_HEIGHT + frame.shape[0], width, 3), dtype=np.uint8)
    out[:STRIP_HEIGHT] = BACKGROUND
    out[STRIP_HEIGHT:] = frame
    cv2.putText(out, text, (3, STRIP_HEIGHT - 5), FONT, scale, TEXT, 1, cv2.LINE_AA)
    return out

"""The stats strip of evaluation GIF frames: drawn above the room, the numbers in it, the room untouched."""

import numpy as np
import pytest

from herd.world.overlay import STRIP_HEIGHT, stats_text, with_stats


def room(height: int = 240, width: int = 440) -> np.ndarray:
    rng = np.random.default_rng(0)
    return rng.integers(0, 256, size=(height, width, 3), dtype=np.uint8)


def test_the_strip_sits_above_the_room_and_leaves_it_as_it_was():
    frame = room()
    out = with_stats(frame, step=37, boxes=4, distance=52.34, total_boxes=10, odometry=60.1)
    assert out.shape == (240 + STRIP_HEIGHT, 440, 3) and out.dtype == np.uint8
    assert np.array_equal(out[STRIP_HEIGHT:], frame)
    strip = out[:STRIP_HEIGHT]
    assert (strip < 128).any() and (strip == 255).mean() > 0.5  # dark text on a white strip


def test_other_numbers_draw_other_pixels_in_the_strip():
    frame = room()
    a = with_stats(frame, step=1, boxes=0, distance=0.0, total_boxes=10)
    b = with_stats(frame, step=2, boxes=0, distance=0.0, total_boxes=10)
    c = with_stats(frame, step=1, boxes=3, distance=12.5, total_boxes=10)
    assert not np.array_equal(a[:STRIP_HEIGHT], b[:STRIP_HEIGHT])
    assert not np.array_equal(a[:STRIP_HEIGHT], c[:STRIP_HEIGHT])


def test_the_text_names_step_boxes_and_distance():
    assert stats_text(37, 4, 10, 52.34, 60.06) == "step 37 | boxes 4/10 | distance 52.3 m | odometry 60.1 m"
    assert stats_text(0, 0, None, 0.0, None) == "step 0 | boxes 0 | distance 0.0 m"


def test_a_narrow_frame_keeps_the_whole_text_inside_it():
    out = with_stats(room(60, 120), step=123, boxes=19, distance=345.6, total_boxes=20, odometry=400.2)
    ink = np.argwhere((out[:STRIP_HEIGHT] < 128).any(axis=2))
    assert ink.size and ink[:, 1].max() < 120 - 1  # the text ends before the right edge


@pytest.mark.parametrize(
    ("frame", "kwargs", "message"),
    [
        (np.zeros((4, 4), np.uint8), {}, "uint8 \\(H, W, 3\\)"),
        (np.zeros((4, 4, 3), np.float32), {}, "uint8 \\(H, W, 3\\)"),
        (np.zeros((4, 4, 3), np.uint8), {"step": -1}, "must be >= 0"),
        (np.zeros((4, 4, 3), np.uint8), {"distance": float("nan")}, "distance finite"),
    ],
)
def test_bad_frames_and_numbers_are_refused(frame, kwargs, message):
    args = {"step": 0, "boxes": 0, "distance": 0.0, **kwargs}
    with pytest.raises(ValueError, match=message):
        with_stats(frame, **args)

"""Top-down frames and GIF/MP4 writing."""

from __future__ import annotations

import math

import cv2
import imageio.v3 as iio
import numpy as np
import pytest

from herd.world.layout import sample_layout
from herd.world.render import VideoWriter, render_frame

PX = 40.0
MARGIN = 0.5


def _uv(x: float, y: float, room_length: float, room_width: float) -> tuple[int, int]:
    """World point -> (row, col) of the frame: y up, with the 0.5 m margin."""
    return int((room_width / 2 + MARGIN - y) * PX), int((x + room_length / 2 + MARGIN) * PX)


def _robot(x: float, y: float, theta: float) -> list[np.ndarray]:
    body = np.array([(-0.285, -0.35), (0.285, -0.35), (0.285, 0.35), (-0.285, 0.35)])
    bumper = np.array([(0.31, -0.53), (0.20, -0.39), (0.20, 0.39), (0.31, 0.53)])
    c, s = math.cos(theta), math.sin(theta)
    rot = np.array([[c, s], [-s, c]])
    return [p @ rot + (x, y) for p in (body, bumper)]


@pytest.fixture(scope="module")
def layout():
    return sample_layout("small_columns", np.random.RandomState(0))


def _frame(layout, robot_xy=(-2.0, -1.0), path=None, px_per_m=PX):
    h = 0.22
    boxes = layout.box_centers[:, None, :] + np.array([(-h, -h), (h, -h), (h, h), (-h, h)])
    return render_frame(
        layout.room_length,
        layout.room_width,
        layout.static_polygons,
        layout.receptacle,
        boxes,
        _robot(*robot_xy, 0.3),
        path=path,
        px_per_m=px_per_m,
    )


def test_frame_shape_and_colours(layout):
    L, W = layout.room_length, layout.room_width
    path = np.array([(-2.0, -1.0), (0.0, 1.5), (2.0, 0.0)])
    img = _frame(layout, path=path)
    assert img.dtype == np.uint8 and img.shape == (int((W + 1) * PX), int((L + 1) * PX), 3)
    back_left = np.array([-2.0, -1.0]) + 0.2 * np.array([-math.cos(0.3) - math.sin(0.3), math.cos(0.3) - math.sin(0.3)])
    r, g, b = (int(v) for v in img[_uv(*back_left, L, W)])  # robot body (its centre has the path's dot)
    assert b > 150 and b > r + 80 and b > g + 60
    r, g, b = (int(v) for v in img[_uv(*layout.receptacle_center, L, W)])  # receptacle, top right
    assert g > r + 30 and g > b + 30
    r, g, b = (int(v) for v in img[_uv(*layout.box_centers[0], L, W)])  # box: brown / orange
    assert r > g > b and r - b > 80
    r, g, b = (int(v) for v in img[_uv(0.0, 1.5, L, W)])  # a path vertex: red dot
    assert r > 180 and g < 80 and b < 80
    assert img[3, 3].max() < 100  # margin beyond the wall: dark
    # floor: light grey somewhere away from everything
    floor = img[_uv(-4.5, 2.2, L, W)]
    assert floor.min() > 200 and np.ptp(floor.astype(int)) < 10


def test_y_up_and_scale(layout):
    img = _frame(layout, robot_xy=(0.0, 2.0), px_per_m=20.0)
    assert img.shape[:2] == (int(6 * 20), int(11 * 20))
    blue = (img[..., 2] > 150) & (img[..., 0] < 100)
    rows, cols = np.nonzero(blue)
    assert abs(rows.mean() - (2.5 + MARGIN - 2.0) * 20) < 3  # y = 2 is near the top
    assert abs(cols.mean() - (5 + MARGIN) * 20) < 3


def test_bad_inputs(layout):
    with pytest.raises(ValueError, match="path"):
        _frame(layout, path=np.array([1.0, 2.0, 3.0]))
    with pytest.raises(ValueError, match="positive"):
        render_frame(0.0, 5.0, [], layout.receptacle, np.zeros((0, 4, 2)), [])
    with pytest.raises(ValueError, match="gif or .mp4"):
        VideoWriter("video.avi")


def _frames(layout, n=4):
    return [_frame(layout, robot_xy=(-3.0 + k, -1.0), px_per_m=20.0) for k in range(n)]


def test_gif_round_trip(tmp_path, layout):
    frames = _frames(layout)
    out = tmp_path / "sub" / "ep.gif"
    with VideoWriter(out, fps=5) as w:
        for f in frames:
            w.append(f)
    back = iio.imread(out, index=None)
    assert back.shape[0] == len(frames) and back.shape[1:3] == frames[0].shape[:2]
    for a, b in zip(back, frames, strict=True):
        # GIF is palette-quantised: most pixels exact or close
        assert np.mean(np.abs(a[..., :3].astype(int) - b.astype(int)) <= 8) > 0.95
    assert not np.array_equal(back[0], back[-1])  # the robot moved


def test_mp4_round_trip(tmp_path, layout):
    frames = _frames(layout, n=5)
    out = tmp_path / "ep.mp4"
    w = VideoWriter(str(out), fps=10)
    for f in frames:
        w.append(f)
    with pytest.raises(ValueError, match="shape"):
        w.append(frames[0][:-2])
    w.close()
    w.close()  # idempotent
    with pytest.raises(ValueError, match="closed"):
        w.append(frames[0])
    assert out.stat().st_size > 0
    cap = cv2.VideoCapture(str(out))
    read = []
    while True:
        ok, f = cap.read()
        if not ok:
            break
        read.append(f)
    cap.release()
    assert len(read) == len(frames) and read[0].shape == frames[0].shape
    # colours survive (BGR on read): mean over the frame within a few levels
    assert np.abs(read[0][..., ::-1].mean(axis=(0, 1)) - frames[0].mean(axis=(0, 1))).max() < 8

"""Episode GIFs side by side: as long as the longest, the shorter holding its last frame, each labelled."""

import imageio.v3 as iio
import numpy as np
import pytest

from herd.evaluation.side_by_side import GAP, LABEL_HEIGHT, shrink, side_by_side
from herd.world.render import VideoWriter


def _gif(path, colours, size=(40, 30)):
    with VideoWriter(path, fps=4) as writer:
        for c in colours:
            writer.append(np.full((*size, 3), c, dtype=np.uint8))
    return path


def test_the_shorter_episode_holds_its_last_frame(tmp_path):
    a = _gif(tmp_path / "a.gif", [0, 50, 100])
    b = _gif(tmp_path / "b.gif", [200, 150])
    frames = iio.imread(side_by_side([a, b], ["SAM", "HeRD"], tmp_path / "ab.gif"), index=None)
    assert frames.shape[:3] == (3, 40 + LABEL_HEIGHT, 2 * 30 + GAP)
    left = frames[:, LABEL_HEIGHT + 20, 15, 0].astype(int)  # the middle of each tile, below its label
    right = frames[:, LABEL_HEIGHT + 20, 30 + GAP + 15, 0].astype(int)
    assert np.abs(left - [0, 50, 100]).max() <= 8  # GIF palette rounding
    assert np.abs(right - [200, 150, 150]).max() <= 8
    assert frames[0, :LABEL_HEIGHT, :30].min() < 128  # the label is drawn


def test_bad_input_is_named(tmp_path):
    a = _gif(tmp_path / "a.gif", [0])
    with pytest.raises(FileNotFoundError, match="missing.gif"):
        side_by_side([a, tmp_path / "missing.gif"], ["x", "y"], tmp_path / "o.gif")
    with pytest.raises(ValueError, match="1 labels for 2"):
        side_by_side([a, a], ["x"], tmp_path / "o.gif")


def test_shrink_fits_a_gif_in_its_budget_and_keeps_the_episode(tmp_path):
    rng = np.random.default_rng(0)
    path = tmp_path / "noisy.gif"  # noise compresses badly: about 1.4 MB as written
    with VideoWriter(path, fps=4) as writer:
        for _ in range(120):
            writer.append(rng.integers(0, 256, (110, 110, 3), dtype=np.uint8))
    assert path.stat().st_size > 500_000
    shrink(path, max_bytes=200_000)
    frames = iio.imread(path, index=None)
    assert path.stat().st_size <= 200_000 and len(frames) >= 15

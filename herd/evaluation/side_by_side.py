"""Two or more episode GIFs side by side in one GIF, each under its label: HeRD beside SAM on one room.

The shorter episodes hold their last frame until the longest ends, so the one that finishes first shows
its final room while the other still drives.

    python -m herd.evaluation.side_by_side SAM.gif HERD.gif --labels SAM HeRD --out room.gif
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from herd.world.render import VideoWriter

LABEL_HEIGHT = 22
GAP = 6


def _read(path: Path) -> list[np.ndarray]:
    import imageio.v3 as iio

    if not path.is_file():
        raise FileNotFoundError(f"no GIF at {path}")
    frames = iio.imread(path, index=None)  # [T, H, W, C]
    return [np.ascontiguousarray(f[..., :3]) for f in frames]


def _labelled(frame: np.ndarray, label: str, height: int, width: int) -> np.ndarray:
    """The frame on a white canvas of the common size, its label in a bar above it."""
    canvas = np.full((height + LABEL_HEIGHT, width, 3), 255, dtype=np.uint8)
    canvas[LABEL_HEIGHT : LABEL_HEIGHT + frame.shape[0], : frame.shape[1]] = frame
    cv2.putText(canvas, label, (4, LABEL_HEIGHT - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    return canvas


def side_by_side(gifs: Sequence[str | Path], labels: Sequence[str], out: str | Path, fps: int = 4) -> Path:
    """Write `out` (.gif or .mp4): the episodes in `gifs` left to right, as many frames as the longest."""
    if len(gifs) < 2:
        raise ValueError(f"side_by_side needs at least two GIFs, got {len(gifs)}")
    if len(labels) != len(gifs):
        raise ValueError(f"{len(labels)} labels for {len(gifs)} GIFs")
    clips = [_read(Path(g)) for g in gifs]
    height = max(c[0].shape[0] for c in clips)
    width = max(c[0].shape[1] for c in clips)
    gap = np.full((height + LABEL_HEIGHT, GAP, 3), 255, dtype=np.uint8)
    out = Path(out)
    with VideoWriter(out, fps=fps) as writer:
        for t in range(max(len(c) for c in clips)):
            frames = [c[min(t, len(c) - 1)] for c in clips]
            tiles = [_labelled(f, label, height, width) for f, label in zip(frames, labels, strict=True)]
            row = [tiles[0]]
            for tile in tiles[1:]:
                row += [gap, tile]
            writer.append(np.concatenate(row, axis=1))
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("gifs", nargs="+", type=Path)
    parser.add_argument("--labels", nargs="+", required=True)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--fps", type=int, default=4)
    args = parser.parse_args(argv)
    print(side_by_side(args.gifs, args.labels, args.out, args.fps))


if __name__ == "__main__":
    main()

"""Two or more episode GIFs side by side in one GIF, each under its label: HeRD beside SAM on one room.

The shorter episodes hold their last frame until the longest ends, so the one that finishes first shows
its final room while the other still drives.

    python -m herd.evaluation.side_by_side SAM.gif HERD.gif --labels SAM HeRD --out room.gif
    python -m herd.evaluation.side_by_side --shrink room.gif          # fit a GIF in --max-bytes

A figure GIF in the repository stays under MAX_BYTES (about 1 MB): `side_by_side` and `shrink` drop every
other frame (the same playback time) and then scale the frames down until it fits.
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
MAX_BYTES = 1_000_000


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


def shrink(path: str | Path, max_bytes: int = MAX_BYTES, fps: float = 4.0) -> Path:
    """Rewrite the GIF at `path` until it fits in `max_bytes`: every other frame first (at half the frame
    rate, so an episode plays as long), then frames scaled down by 0.75 at a time."""
    path = Path(path)
    frames, rate, scale = _read(path), float(fps), 1.0
    while path.stat().st_size > max_bytes:
        if len(frames) > 40 and rate >= 1.0:
            frames, rate = frames[::2], rate / 2
        else:
            scale *= 0.75
            if scale < 0.2:
                raise ValueError(f"{path} does not fit in {max_bytes} bytes even at a fifth of its size")
        h, w = frames[0].shape[:2]
        size = (max(1, int(w * scale)), max(1, int(h * scale)))
        with VideoWriter(path, fps=rate) as writer:
            for frame in frames:
                writer.append(frame if scale == 1.0 else cv2.resize(frame, size, interpolation=cv2.INTER_AREA))
    return path


def side_by_side(
    gifs: Sequence[str | Path], labels: Sequence[str], out: str | Path, fps: int = 4, max_bytes: int = MAX_BYTES
) -> Path:
    """Write `out` (.gif or .mp4): the episodes in `gifs` left to right, as many frames as the longest;
    a GIF is then shrunk to `max_bytes`."""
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
    return shrink(out, max_bytes, fps) if out.suffix == ".gif" else out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m herd.evaluation.side_by_side",
        description=__doc__.splitlines()[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("gifs", nargs="+", type=Path)
    parser.add_argument("--labels", nargs="+")
    parser.add_argument("--out", type=Path)
    parser.add_argument("--fps", type=int, default=4)
    parser.add_argument("--max-bytes", type=int, default=MAX_BYTES, help=f"GIF size budget (default {MAX_BYTES})")
    parser.add_argument("--shrink", action="store_true", help="fit each given GIF in --max-bytes, in place")
    args = parser.parse_args(argv)
    try:
        if args.shrink:
            for gif in args.gifs:
                print(shrink(gif, args.max_bytes, args.fps), f"{gif.stat().st_size / 1e6:.2f} MB")
            return
        if args.out is None or args.labels is None:
            parser.error("--out and --labels are needed to put GIFs side by side")
        print(side_by_side(args.gifs, args.labels, args.out, args.fps, args.max_bytes))
    except (FileNotFoundError, ValueError) as err:
        parser.error(str(err))


if __name__ == "__main__":
    main()

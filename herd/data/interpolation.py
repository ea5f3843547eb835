"""Resample a recorded drive to the diffusion horizon by arc length, keeping every recorded point exactly.

The diffusion model always sees 32 waypoints (reference §10-11); a drive records 3 to 32 points about
0.3 m apart. Inserting the missing points evenly along the path's length (not by index) keeps the
spacing of the output close to even, and keeping the originals bit-exact lets the suffix augmentation
start a sample at each recorded point with the state that was observed there.
"""

from __future__ import annotations

import numpy as np

HORIZON = 32  # waypoints per diffusion sample (reference `horizon`)


def arc_length(points: np.ndarray) -> np.ndarray:
    """Cumulative distance along `points` [N, 2], starting at 0 ([N])."""
    points = np.asarray(points, dtype=np.float64)
    steps = np.hypot(*np.diff(points, axis=0).T) if len(points) > 1 else np.zeros(0)
    return np.concatenate([[0.0], np.cumsum(steps)])


def interpolate_path(points: np.ndarray, length: int = HORIZON) -> tuple[np.ndarray, np.ndarray]:
    """(path [length, 2], mask [length]) with the N recorded points at the mask and length - N inserted ones.

    As the reference's `interpolate_trajectory`: the inserted points sit at normalised arc lengths
    linspace(0, 1, length - N + 2)[1:-1] (linear interpolation between the recorded points), merged
    with the originals in order of arc length. An original ties before an inserted point at the same
    arc length, so the first and last entries are always the first recorded point and the goal.
    """
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 2:
        raise ValueError(f"points must be [N, 2], got shape {points.shape}")
    n = len(points)
    if not 1 <= n <= length:
        raise ValueError(f"cannot interpolate {n} points to {length}: need 1 <= N <= {length}")
    if not np.isfinite(points).all():
        raise ValueError("points contain NaN or infinity")
    s = arc_length(points)
    total = s[-1]
    s_orig = s / total if total > 0 else np.zeros(n)  # a drive that never moved: every point at 0
    s_new = np.linspace(0.0, 1.0, length - n + 2)[1:-1]
    if total > 0:
        new = np.stack([np.interp(s_new, s_orig, points[:, 0]), np.interp(s_new, s_orig, points[:, 1])], axis=1)
    else:
        new = np.repeat(points[:1], len(s_new), axis=0)
    keys = np.concatenate([s_orig, s_new])
    is_orig = np.concatenate([np.ones(n, dtype=bool), np.zeros(len(s_new), dtype=bool)])
    # sort by arc length, originals first on ties (lexsort is stable; its last key is the primary one);
    # inserted points lie strictly inside (0, 1), so the goal (s = 1) stays last
    order = np.lexsort((~is_orig, keys))
    if total == 0:  # all keys tie at 0 except the inserted ones; keep the originals' goal at the end
        order = np.concatenate([np.arange(n - 1), np.arange(n, length), [n - 1]])
    path = np.concatenate([points, new])[order]
    mask = is_orig[order]
    return path, mask

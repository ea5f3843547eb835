"""Grid shortest paths on the configuration spaces: straight check, SPFA, simplify, prune (reference §4)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from herd.world.config import PX_PER_M
from herd.world.grid import ConfigSpaces, MapGeometry, distance_field


@njit(cache=True)
def _line_free(free, r0, c0, r1, c1):
    """True when every pixel of skimage.draw.line(r0, c0, r1, c1) is free (same Bresenham pixels)."""
    if not free[r1, c1]:
        return False
    steep = False
    r = r0
    c = c0
    dr = abs(r1 - r0)
    dc = abs(c1 - c0)
    sc = 1 if c1 - c > 0 else -1
    sr = 1 if r1 - r > 0 else -1
    if dr > dc:
        steep = True
        r, c = c, r
        dr, dc = dc, dr
        sr, sc = sc, sr
    d = 2 * dr - dc
    for _ in range(dc):
        if steep:
            if not free[c, r]:
                return False
        elif not free[r, c]:
            return False
        while d >= 0:
            r += sr
            d -= 2 * dc
        c += sc
        d += 2 * dr
    return True


@njit(cache=True)
def _douglas_peucker(coords, tolerance):
    """Keep-mask of skimage.measure.approximate_polygon(coords, tolerance), same arithmetic."""
    n = coords.shape[0]
    chain = np.zeros(n, np.bool_)
    chain[0] = True
    chain[n - 1] = True
    stack = np.empty((2 * n + 2, 2), np.int64)
    stack[0, 0] = 0
    stack[0, 1] = n - 1
    top = 1
    while top > 0:
        top -= 1
        start = stack[top, 0]
        end = stack[top, 1]
        r0 = coords[start, 0]
        c0 = coords[start, 1]
        r1 = coords[end, 0]
        c1 = coords[end, 1]
        dr = r1 - r0
        dc = c1 - c0
        angle = -np.arctan2(dr, dc)
        cos_a = np.cos(angle)
        sin_a = np.sin(angle)
        seg_dist = c0 * sin_a + r0 * cos_a
        best = -1.0
        best_k = -1
        for k in range(start + 1, end):
            r = coords[k, 0]
            c = coords[k, 1]
            dr0 = r - r0
            dc0 = c - c0
            dr1 = r - r1
            dc1 = c - c1
            if dr0 * dr + dc0 * dc > 0 and -dr1 * dr - dc1 * dc > 0:
                dist = abs(r * cos_a + c * sin_a - seg_dist)
            else:
                dist = min(np.sqrt(dc0**2 + dr0**2), np.sqrt(dc1**2 + dr1**2))
            if dist > best:  # first maximum, as np.argmax
                best = dist
                best_k = k
        if best > tolerance:
            stack[top, 0] = best_k
            stack[top, 1] = end
            stack[top + 1, 0] = start
            stack[top + 1, 1] = best_k
            top += 2
            chain[best_k] = True
    return chain


@njit(cache=True)
def _pixel_path(parents, cols, target, source, free):
    """Backtrack target -> source, simplify (tolerance 1 px), prune by line of sight on `free`.

    Returns (K, 2) int64 pixels ordered target -> source, as the reference before its reversal.
    """
    n = parents.shape[0]
    buf = np.empty((n + 1, 2), np.int64)
    cur = target
    m = 0
    buf[0, 0] = cur // cols
    buf[0, 1] = cur % cols
    m = 1
    while cur != source and m <= n:
        p = parents[cur]
        if p < 0:
            break
        cur = p
        buf[m, 0] = cur // cols
        buf[m, 1] = cur % cols
        m += 1
    coords = buf[:m].astype(np.float64)
    keep = _douglas_peucker(coords, 1.0)
    simple = buf[:m][keep]
    k = simple.shape[0]
    out = np.empty((k, 2), np.int64)
    out[0] = simple[0]
    q = 1
    for i in range(1, k - 1):
        a = out[q - 1]
        b = simple[i + 1]
        if not _line_free(free, a[0], a[1], b[0], b[1]):
            out[q] = simple[i]
            q += 1
    if k > 1:
        out[q] = simple[k - 1]
        q += 1
    return out[:q]


@dataclass
class DistanceField:
    """Geodesic distances (px) and parents from one source pixel on the robot c-space."""

    dist: np.ndarray  # float64 (rows, cols)
    parents: np.ndarray  # int32 (rows * cols,), flat i*cols+j, -1 at the source / unreachable
    source: tuple[int, int]  # (i, j) snapped source pixel


def path_length(path: np.ndarray) -> float:
    """Polyline length (metres for world paths)."""
    path = np.asarray(path, dtype=np.float64)
    if len(path) < 2:
        return 0.0
    return float(np.sqrt((np.diff(path, axis=0) ** 2).sum(axis=1)).sum())


def _xy(a, what: str) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.shape != (2,):
        raise ValueError(f"{what} must be an (x, y) point, got shape {a.shape}")
    return a


class Planner:
    """Shortest paths on the configuration spaces (reference §4), one per reset."""

    def __init__(self, geom: MapGeometry, cspaces: ConfigSpaces):
        if cspaces.free.shape != (geom.rows, geom.cols):
            raise ValueError(f"c-space shape {cspaces.free.shape} does not match {geom}")
        self.geom = geom
        self.cspaces = cspaces
        self._free = np.ascontiguousarray(cspaces.free, dtype=np.bool_)
        self._free_thin = np.ascontiguousarray(cspaces.free_thin, dtype=np.bool_)
        self._receptacle_xy: np.ndarray | None = None
        self._receptacle_field: DistanceField | None = None
        # snapped box pixel -> (first x, first y, last x, last y, inner length) or () for a straight path
        self._interior_cache: dict[tuple[int, int], tuple] = {}

    # pixels -----------------------------------------------------------------------------------
    def _pixel(self, xy: np.ndarray) -> tuple[int, int]:
        """Scalar world_to_pixel (floor, clipped), without the array overhead."""
        g = self.geom
        i = math.floor(g.rows / 2 - float(xy[1]) * PX_PER_M)
        j = math.floor(g.cols / 2 + float(xy[0]) * PX_PER_M)
        return min(max(i, 0), g.rows - 1), min(max(j, 0), g.cols - 1)

    def _snap_pixel(self, ij: tuple[int, int], thin: bool = False) -> tuple[int, int]:
        nearest = self.cspaces.nearest_free_thin if thin else self.cspaces.nearest_free
        return int(nearest[0, ij[0], ij[1]]), int(nearest[1, ij[0], ij[1]])

    def snap_source(self, xy: np.ndarray) -> tuple[int, int]:
        """The c-space pixel a path or field from world point `xy` starts at."""
        return self._snap_pixel(self._pixel(_xy(xy, "source")))

    def snap(self, ij: np.ndarray, thin: bool = False) -> np.ndarray:
        """(..., 2) pixels -> nearest free pixel of the c-space (thin: of `free_thin`)."""
        ij = np.asarray(ij, dtype=np.int64)
        if ij.shape[-1:] != (2,):
            raise ValueError(f"snap expects (..., 2) pixels, got shape {ij.shape}")
        i, j = ij[..., 0], ij[..., 1]
        if (i < 0).any() or (i >= self.geom.rows).any() or (j < 0).any() or (j >= self.geom.cols).any():
            raise ValueError(f"pixels {ij.tolist()} lie outside the {self.geom.rows}x{self.geom.cols} map")
        nearest = self.cspaces.nearest_free_thin if thin else self.cspaces.nearest_free
        return np.stack([nearest[0, i, j], nearest[1, i, j]], axis=-1).astype(np.int64)

    def line_is_free(self, a_ij, b_ij, thin: bool = True) -> bool:
        """Is the Bresenham line a->b (skimage.draw.line pixels) inside free_thin (or free)?"""
        r0, c0 = int(a_ij[0]), int(a_ij[1])
        r1, c1 = int(b_ij[0]), int(b_ij[1])
        rows, cols = self.geom.rows, self.geom.cols
        for r, c in ((r0, c0), (r1, c1)):
            if not (0 <= r < rows and 0 <= c < cols):
                raise ValueError(f"pixel ({r}, {c}) lies outside the {rows}x{cols} map")
        return bool(_line_free(self._free_thin if thin else self._free, r0, c0, r1, c1))

    def nearest_free_world(self, xy: np.ndarray) -> np.ndarray:
        """Centre (metres) of the nearest free c-space pixel, e.g. to teleport stuck boxes.

        The centre, not pixel_to_world's corner, so that world_to_pixel of the result is that free pixel.
        """
        return self.geom.pixel_to_world(self.snap(self.geom.world_to_pixel(xy)) + 0.5)

    # fields and paths -------------------------------------------------------------------------
    def field_from(self, xy: np.ndarray) -> DistanceField:
        """Distance field on the c-space from the snapped pixel of world point `xy`."""
        src = self._snap_pixel(self._pixel(_xy(xy, "field source")))
        dist, parents = distance_field(self._free, src)
        return DistanceField(dist=dist, parents=parents, source=src)

    def _pruned_pixels(self, field: DistanceField, target_px: tuple[int, int]) -> np.ndarray:
        cols = self.geom.cols
        s = field.source[0] * cols + field.source[1]
        return _pixel_path(field.parents, cols, target_px[0] * cols + target_px[1], s, self._free)

    def _finish(self, pixels: np.ndarray, start_xy: np.ndarray, end_xy: np.ndarray) -> np.ndarray:
        """Pixels ordered end -> start: to metres, reverse, exact endpoints (reference steps 5-6)."""
        if len(pixels) < 2:
            return np.stack([start_xy, end_xy])
        path = self.geom.pixel_to_world(pixels[::-1])
        path[0] = start_xy
        path[-1] = end_xy
        return path

    def shortest_path(self, src_xy, dst_xy, check_straight: bool, field: DistanceField | None = None) -> np.ndarray:
        """World path src -> dst (float64 (N, 2)); `field` may be reused if rooted at the snapped src."""
        src = _xy(src_xy, "src_xy")
        dst = _xy(dst_xy, "dst_xy")
        if check_straight:
            a, b = self._pixel(src), self._pixel(dst)
            if _line_free(self._free_thin, a[0], a[1], b[0], b[1]):
                return np.stack([src, dst])
        s = self._snap_pixel(self._pixel(src))
        t = self._snap_pixel(self._pixel(dst))
        if field is None:
            dist, parents = distance_field(self._free, s)
            field = DistanceField(dist=dist, parents=parents, source=s)
        elif tuple(field.source) != s:
            raise ValueError(f"field is rooted at {field.source}, not at the snapped source pixel {s}")
        return self._finish(self._pruned_pixels(field, t), src, dst)

    def path_to_root(self, field: DistanceField, target_xy, root_xy) -> np.ndarray:
        """World path root -> target through a field rooted at the snapped root pixel."""
        target = _xy(target_xy, "target_xy")
        root = _xy(root_xy, "root_xy")
        t = self._snap_pixel(self._pixel(target))
        return self._finish(self._pruned_pixels(field, t), root, target)

    # receptacle progress ----------------------------------------------------------------------
    def set_receptacle(self, receptacle_xy: np.ndarray) -> DistanceField:
        """Build the receptacle-rooted field once per reset (and clear the path cache)."""
        self._receptacle_xy = _xy(receptacle_xy, "receptacle_xy").copy()
        self._receptacle_field = self.field_from(self._receptacle_xy)
        self._interior_cache.clear()
        return self._receptacle_field

    @property
    def receptacle_field(self) -> DistanceField | None:
        return self._receptacle_field

    def receptacle_distance(self, box_xy: np.ndarray) -> float:
        """Length (m) of the pruned path receptacle -> box; interior points cached per snapped pixel."""
        if self._receptacle_field is None or self._receptacle_xy is None:
            raise ValueError("receptacle_distance needs set_receptacle(receptacle_xy) first")
        bx, by = float(box_xy[0]), float(box_xy[1])
        t = self._snap_pixel(self._pixel((bx, by)))
        entry = self._interior_cache.get(t)
        if entry is None:
            pixels = self._pruned_pixels(self._receptacle_field, t)
            # pixels run box -> receptacle; both ends are replaced by the exact points
            if len(pixels) > 2:
                interior = self.geom.pixel_to_world(pixels[1:-1])
                f, last = interior[0], interior[-1]
                entry = (float(f[0]), float(f[1]), float(last[0]), float(last[1]), path_length(interior))
            else:
                entry = ()
            self._interior_cache[t] = entry
        rx, ry = float(self._receptacle_xy[0]), float(self._receptacle_xy[1])
        if not entry:
            return math.hypot(bx - rx, by - ry)
        fx, fy, lx, ly, inner = entry
        return math.hypot(bx - fx, by - fy) + inner + math.hypot(lx - rx, ly - ry)

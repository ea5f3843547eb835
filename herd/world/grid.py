"""Occupancy maps, configuration spaces and 8-connected geodesic distance fields (reference §4)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numba import njit
from scipy import ndimage

from herd.world.config import LOCAL_MAP_PIXELS, PX_PER_M, ROBOT_HALF_WIDTH, ROBOT_RADIUS

SMALL_MAP_PIXELS = LOCAL_MAP_PIXELS + 20  # 116: the reference rasterises onto this window
_HALF_SMALL = SMALL_MAP_PIXELS // 2  # 58
ROBOT_RADIUS_PX = int(math.floor(ROBOT_RADIUS * PX_PER_M))  # 6
ROBOT_HALF_WIDTH_PX = int(math.floor(ROBOT_HALF_WIDTH * PX_PER_M))  # 4


def _padded_size(extent_m: float) -> int:
    return 2 * math.ceil((extent_m * PX_PER_M + LOCAL_MAP_PIXELS * math.sqrt(2)) / 2)


@dataclass(frozen=True)
class MapGeometry:
    """Size of the padded global map and the world <-> pixel mapping (row i down, column j right)."""

    rows: int
    cols: int

    @classmethod
    def for_room(cls, room_length: float, room_width: float) -> MapGeometry:
        """Rows follow the room width (y), columns the room length (x): 232x232 for 10x10 m."""
        if not (room_length > 0 and room_width > 0):
            raise ValueError(f"room size must be positive, got {room_length} x {room_width}")
        return cls(rows=_padded_size(room_width), cols=_padded_size(room_length))

    @property
    def window(self) -> tuple[int, int]:
        """(row, col) offset of the 116x116 small-map window inside the global map."""
        return (self.rows - SMALL_MAP_PIXELS) // 2, (self.cols - SMALL_MAP_PIXELS) // 2

    def world_to_pixel(self, xy: np.ndarray) -> np.ndarray:
        """(..., 2) metres -> (..., 2) int64 (i, j) with floor, clipped to the map."""
        xy = np.asarray(xy, dtype=np.float64)
        if xy.shape[-1:] != (2,):
            raise ValueError(f"world_to_pixel expects (..., 2) coordinates, got shape {xy.shape}")
        i = np.floor(self.rows / 2 - xy[..., 1] * PX_PER_M)
        j = np.floor(self.cols / 2 + xy[..., 0] * PX_PER_M)
        out = np.empty(xy.shape, dtype=np.int64)
        out[..., 0] = np.clip(i, 0, self.rows - 1)
        out[..., 1] = np.clip(j, 0, self.cols - 1)
        return out

    def pixel_to_world(self, ij: np.ndarray) -> np.ndarray:
        """(..., 2) pixel (i, j) -> (..., 2) metres (x, y); an integer pixel maps to its top-left corner."""
        ij = np.asarray(ij)
        if ij.shape[-1:] != (2,):
            raise ValueError(f"pixel_to_world expects (..., 2) pixels, got shape {ij.shape}")
        out = np.empty(ij.shape, dtype=np.float64)
        out[..., 0] = (ij[..., 1] - self.cols / 2) / PX_PER_M
        out[..., 1] = (self.rows / 2 - ij[..., 0]) / PX_PER_M
        return out


def _small_map_points(poly: np.ndarray) -> np.ndarray:
    poly = np.asarray(poly, dtype=np.float64)
    if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) == 0:
        raise ValueError(f"each polygon must be an (N, 2) array of metres, got shape {poly.shape}")
    t = np.trunc(poly * PX_PER_M).astype(np.int32)  # int() truncation, as the reference
    pts = np.empty_like(t)
    pts[:, 0] = t[:, 0] + _HALF_SMALL  # column
    pts[:, 1] = SMALL_MAP_PIXELS - (t[:, 1] + _HALF_SMALL)  # row
    return pts


def rasterize_polygons(
    geom: MapGeometry, polygons: Sequence[np.ndarray], out: np.ndarray, value: int = 1
) -> np.ndarray:
    """Fill polygons (metres) into the global map `out` exactly as the reference small-map fillPoly."""
    if out.shape != (geom.rows, geom.cols):
        raise ValueError(f"out has shape {out.shape}, expected {(geom.rows, geom.cols)}")
    r0, c0 = geom.window
    view = out[r0 : r0 + SMALL_MAP_PIXELS, c0 : c0 + SMALL_MAP_PIXELS]
    direct = out.dtype == np.uint8 and 0 <= value <= 255
    target = view if direct else np.zeros(view.shape, dtype=np.uint8)
    for poly in polygons:  # one call per polygon: a single fillPoly call XORs overlaps
        cv2.fillPoly(target, [_small_map_points(poly)], int(value) if direct else 1)
    if not direct:
        view[target.astype(bool)] = value
    return out


def static_obstacle_map(geom: MapGeometry, polygons: Sequence[np.ndarray]) -> np.ndarray:
    """uint8 map: 1 outside the small-map window and on obstacles, 0 on the floor."""
    obstacles = np.ones((geom.rows, geom.cols), dtype=np.uint8)
    r0, c0 = geom.window
    obstacles[r0 : r0 + SMALL_MAP_PIXELS, c0 : c0 + SMALL_MAP_PIXELS] = 0
    return rasterize_polygons(geom, polygons, obstacles, 1)


def disk(radius: int) -> np.ndarray:
    """uint8 disc footprint, identical to skimage.morphology.disk(radius)."""
    r = np.arange(-radius, radius + 1)
    return (r[:, None] ** 2 + r[None, :] ** 2 <= radius**2).astype(np.uint8)


@dataclass
class ConfigSpaces:
    """Free space for the robot's disc (`free`) and its half width (`free_thin`), with helpers."""

    free: np.ndarray  # bool (rows, cols)
    free_thin: np.ndarray  # bool (rows, cols)
    nearest_free: np.ndarray  # int32 (2, rows, cols): nearest pixel with free == True
    nearest_free_thin: np.ndarray  # int32 (2, rows, cols)
    clearance: np.ndarray  # float32 (rows, cols): metres to the nearest raw obstacle pixel


def _nearest(free: np.ndarray, what: str) -> np.ndarray:
    if not free.any():
        raise ValueError(f"configuration space {what!r} has no free pixel (obstacles cover the map)")
    idx = ndimage.distance_transform_edt(~free, return_distances=False, return_indices=True)
    return idx.astype(np.int32)


def configuration_spaces(obstacles: np.ndarray) -> ConfigSpaces:
    """Dilate obstacles by the robot radius (6 px) and half width (4 px), once per reset."""
    if obstacles.ndim != 2:
        raise ValueError(f"obstacles must be a 2-D map, got shape {obstacles.shape}")
    occ = (np.asarray(obstacles) != 0).astype(np.uint8)
    # cv2.dilate ignores the outside of the image, as binary_dilation's border_value=0
    free = cv2.dilate(occ, disk(ROBOT_RADIUS_PX)) == 0
    free_thin = cv2.dilate(occ, disk(ROBOT_HALF_WIDTH_PX)) == 0
    if occ.any():
        clearance = (ndimage.distance_transform_edt(occ == 0) / PX_PER_M).astype(np.float32)
    else:
        clearance = np.full(occ.shape, np.inf, dtype=np.float32)
    return ConfigSpaces(
        free=free,
        free_thin=free_thin,
        nearest_free=_nearest(free, "free"),
        nearest_free_thin=_nearest(free_thin, "free_thin"),
        clearance=clearance,
    )


_SQRT2 = math.sqrt(2.0)


@njit(cache=True)
def _dijkstra8(free, si, sj):
    """Dijkstra with one FIFO per edge weight: pops are non-decreasing, so each FIFO stays sorted."""
    rows, cols = free.shape
    n = rows * cols
    dist = np.full(n, np.inf)
    parent = np.full(n, -1, np.int32)
    done = np.zeros(n, np.bool_)
    flat = free.ravel()
    cap = 4 * n + 1  # each settled node pushes at most 4 entries into each queue
    qa_node = np.empty(cap, np.int32)
    qa_key = np.empty(cap, np.float64)
    qb_node = np.empty(cap, np.int32)
    qb_key = np.empty(cap, np.float64)
    ha = 0
    ta = 0
    hb = 0
    tb = 0
    s = si * cols + sj
    dist[s] = 0.0
    qa_node[0] = s
    qa_key[0] = 0.0
    ta = 1
    sqrt2 = 1.4142135623730951
    while ha < ta or hb < tb:
        if ha < ta and (hb >= tb or qa_key[ha] <= qb_key[hb]):
            u = qa_node[ha]
            ha += 1
        else:
            u = qb_node[hb]
            hb += 1
        if done[u]:
            continue
        done[u] = True
        d = dist[u]
        i = u // cols
        j = u - i * cols
        for di in range(-1, 2):
            ni = i + di
            if ni < 0 or ni >= rows:
                continue
            for dj in range(-1, 2):
                if di == 0 and dj == 0:
                    continue
                nj = j + dj
                if nj < 0 or nj >= cols:
                    continue
                v = ni * cols + nj
                if done[v] or not flat[v]:
                    continue
                diag = di != 0 and dj != 0
                nd = d + (sqrt2 if diag else 1.0)
                if nd < dist[v]:
                    dist[v] = nd
                    parent[v] = u
                    if diag:
                        qb_node[tb] = v
                        qb_key[tb] = nd
                        tb += 1
                    else:
                        qa_node[ta] = v
                        qa_key[ta] = nd
                        ta += 1
    for k in range(n):
        if not done[k]:
            dist[k] = 0.0
    return dist.reshape(rows, cols), parent


def distance_field(free: np.ndarray, source: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """8-connected geodesic distance (px) over `free` from `source`, with the reference SPFA conventions.

    Unreachable and non-free cells get dist 0.0 and parent -1; parents are flat indices i*cols+j;
    the source has dist 0 and parent -1.
    """
    if free.ndim != 2:
        raise ValueError(f"free must be a 2-D map, got shape {free.shape}")
    free = np.ascontiguousarray(free, dtype=np.bool_)
    si, sj = int(source[0]), int(source[1])
    if not (0 <= si < free.shape[0] and 0 <= sj < free.shape[1]):
        raise ValueError(f"source {source} lies outside the map of shape {free.shape}")
    if not free[si, sj]:
        raise ValueError(f"source {source} is not a free cell (snap it first)")
    return _dijkstra8(free, si, sj)

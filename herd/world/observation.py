"""Robot-centric 4-channel observation (reference §5) and the 24-number low-dimensional state."""

from __future__ import annotations

import math

import cv2
import numpy as np
from numba import njit
from scipy import special

from herd.world.config import LOCAL_MAP_PIXELS, PX_PER_M, ROBOT_FOOTPRINT, ROBOT_RADIUS
from herd.world.grid import SMALL_MAP_PIXELS, MapGeometry, rasterize_polygons

# Semantic values of channel 0, as v / MAX_SEG_INDEX (reference §5).
MAX_SEG_INDEX = 8
SEG_OBSTACLE, SEG_FLOOR, SEG_RECEPTACLE, SEG_BOX, SEG_ROBOT = 0, 1, 3, 4, 5
# uint8 value of each segment index, computed as the reference does: float v/8 * 255, truncated.
_SEG_LUT = (np.arange(256, dtype=np.float64) / MAX_SEG_INDEX * 255).clip(0, 255).astype(np.uint8)

OUT = LOCAL_MAP_PIXELS  # 96
CROP = int(2 * math.ceil(OUT * math.sqrt(2) / 2))  # 136 = round_up_to_even(96 * sqrt 2)
HALF_CROP = CROP // 2
# Distance channels: px -> m, / (sqrt2 * 96 / 9.6 = 14.142 m), * shortest_path_channel_scale 0.25.
DIST_NORM_M = math.sqrt(2) * OUT / PX_PER_M
DIST_CHANNEL_SCALE = 0.25
_PAD = HALF_CROP + 2  # padding of the static semantic map, so every crop slice stays in bounds


def scale_distance(dist_px: np.ndarray) -> np.ndarray:
    """Distance in map pixels -> channel value in [0, 1] (about 0.0177 per metre)."""
    return dist_px / PX_PER_M / DIST_NORM_M * DIST_CHANNEL_SCALE


def robot_mask() -> np.ndarray:
    """Constant channel 1: disc of int(2 * 0.659 * 9.6) = 12 px diameter centred at (48, 48)."""
    diameter = int(2 * ROBOT_RADIUS * PX_PER_M)
    mask = np.zeros((OUT, OUT), dtype=np.float64)
    lo, hi = OUT // 2 - diameter // 2, OUT // 2 + diameter // 2
    ii, jj = np.mgrid[lo:hi, lo:hi]
    inside = np.hypot(ii + 0.5 - OUT / 2, jj + 0.5 - OUT / 2) < diameter / 2
    mask[lo:hi, lo:hi] = inside
    return mask


def rotation_source_coords(angle_deg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Crop coordinates read by each pixel of the 96x96 centre of scipy.ndimage.rotate(crop, angle, order=0).

    Same matrix, output shape, centres, summation order, rounding (floor(c + 0.5)) and constant-mode
    bounds (0 <= c <= 135) as scipy, so the gather equals the literal rotate-then-crop.
    Returns (rows, cols) int arrays in [0, 136) and the bool mask of pixels inside the crop.
    """
    c, s = special.cosdg(angle_deg), special.sindg(angle_deg)
    matrix = np.array([[c, s], [-s, c]])
    bounds = matrix @ np.array([[0, 0, CROP, CROP], [0, CROP, 0, CROP]], dtype=np.float64)
    h_out, w_out = (np.ptp(bounds, axis=1) + 0.5).astype(int)  # scipy's reshape=True output size
    out_centre = matrix @ ((np.array([h_out, w_out]) - 1) / 2)
    off_r = (CROP - 1) / 2 - out_centre[0]
    off_c = (CROP - 1) / 2 - out_centre[1]
    r = np.arange(h_out // 2 - OUT // 2, h_out // 2 + OUT // 2, dtype=np.float64)[:, None]
    q = np.arange(w_out // 2 - OUT // 2, w_out // 2 + OUT // 2, dtype=np.float64)[None, :]
    src_r = (off_r + r * c) + q * s
    src_c = (off_c + r * -s) + q * c
    valid = (src_r >= 0) & (src_r <= CROP - 1) & (src_c >= 0) & (src_c <= CROP - 1)
    # Clipped to >= 0 first, so truncation equals floor.
    rows = (np.clip(src_r, 0, CROP - 1) + 0.5).astype(np.intp)
    cols = (np.clip(src_c, 0, CROP - 1) + 0.5).astype(np.intp)
    return rows, cols, valid


def vertex_pixels(geom: MapGeometry, vertices: np.ndarray) -> np.ndarray:
    """World vertices (..., 2) -> global (col, row) int32, with rasterize_polygons' truncation convention."""
    v = np.asarray(vertices, dtype=np.float64) * PX_PER_M
    cols = geom.cols // 2 + np.trunc(v[..., 0])
    rows = geom.rows // 2 - np.trunc(v[..., 1])
    return np.stack([cols, rows], axis=-1).astype(np.int32)


def robot_footprint(pose: np.ndarray) -> np.ndarray:
    """ROBOT_FOOTPRINT (body frame) placed at pose (x, y, theta): (4, 2) world vertices."""
    x, y, theta = pose
    c, s = math.cos(theta), math.sin(theta)
    fp = np.asarray(ROBOT_FOOTPRINT, dtype=np.float64)
    return fp @ np.array([[c, s], [-s, c]]) + (x, y)


@njit(cache=True)
def _gather(obs, crop, rows, cols, valid, lut, robot_field, rec_flat, oi, oj, map_rows, map_cols):
    """Channels 0, 2 and 3 from the rotation's source pixels, in one pass (the numpy expressions, fused).

    Channel 0 reads the semantic crop; 2 and 3 the robot and receptacle distances (pixels past the map
    read 0), each shifted to a minimum of 0 and scaled to uint8 as `np.clip(v * 255, 0, 255)`.
    """
    n_r, n_c = rows.shape
    robot = np.empty((n_r, n_c))
    rec = np.empty((n_r, n_c))
    lo_robot = lo_rec = np.inf
    for r in range(n_r):
        for c in range(n_c):
            i, j, ok = rows[r, c], cols[r, c], valid[r, c]
            obs[0, r, c] = lut[crop[i, j]] if ok else lut[0]
            gi, gj = i + oi, j + oj
            ok = ok and 0 <= gi < map_rows and 0 <= gj < map_cols
            vr = robot_field[gi * map_cols + gj] / PX_PER_M / DIST_NORM_M * DIST_CHANNEL_SCALE if ok else 0.0
            vc = rec_flat[gi * map_cols + gj] if ok else 0.0
            robot[r, c], rec[r, c] = vr, vc
            lo_robot, lo_rec = min(lo_robot, vr), min(lo_rec, vc)
    for r in range(n_r):
        for c in range(n_c):
            obs[2, r, c] = np.uint8(min(max((robot[r, c] - lo_robot) * 255, 0.0), 255.0))
            obs[3, r, c] = np.uint8(min(max((rec[r, c] - lo_rec) * 255, 0.0), 255.0))


class ObservationBuilder:
    """4-channel 96x96 uint8 robot-centric map (reference §5), channels first."""

    def __init__(
        self,
        geom: MapGeometry,
        static_obstacles: np.ndarray,
        receptacle: np.ndarray,
        receptacle_field: np.ndarray,
    ) -> None:
        """Precompute per reset; `receptacle` is its (k, 2) world polygon or a (rows, cols) mask."""
        shape = (geom.rows, geom.cols)
        static_obstacles = np.asarray(static_obstacles)
        receptacle = np.asarray(receptacle)
        receptacle_field = np.asarray(receptacle_field, dtype=np.float64)
        if static_obstacles.shape != shape:
            raise ValueError(f"static_obstacles must have shape {shape}, got {static_obstacles.shape}")
        if receptacle_field.shape != shape:
            raise ValueError(f"receptacle_field must have shape {shape}, got {receptacle_field.shape}")
        if receptacle.shape == shape:
            rec_mask = receptacle.astype(bool)
        elif receptacle.ndim == 2 and receptacle.shape[1] == 2 and len(receptacle) >= 3:
            rec_mask = rasterize_polygons(geom, [receptacle.astype(np.float64)], np.zeros(shape, np.uint8)) > 0
        else:
            raise ValueError(f"receptacle must be a (k, 2) polygon or a {shape} mask, got {receptacle.shape}")
        self.geom = geom
        seg = np.where(static_obstacles != 0, SEG_OBSTACLE, SEG_FLOOR).astype(np.uint8)
        seg[rec_mask] = SEG_RECEPTACLE
        self._seg_pad = np.pad(seg, _PAD)  # zeros (obstacle) around the map
        r0, c0 = geom.window
        self._window = (r0, c0, r0 + SMALL_MAP_PIXELS - 1, c0 + SMALL_MAP_PIXELS - 1)  # inclusive bounds
        window = np.zeros(shape, np.uint8)
        window[r0 : r0 + SMALL_MAP_PIXELS, c0 : c0 + SMALL_MAP_PIXELS] = 1
        self._window_pad = np.pad(window, _PAD)
        self._rec_flat = scale_distance(receptacle_field).ravel()
        self._mask = (robot_mask() * 255).astype(np.uint8)

    def _in_window(self, px: np.ndarray) -> bool:
        """All (col, row) vertex pixels inside the small-map window (always, for objects in the room)."""
        if px.size == 0:
            return True
        r0, c0, r1, c1 = self._window
        cols, rows = px[..., 0], px[..., 1]
        return bool(cols.min() >= c0 and cols.max() <= c1 and rows.min() >= r0 and rows.max() <= r1)

    def build(self, robot_pose: np.ndarray, box_polygons: np.ndarray, robot_field: np.ndarray) -> np.ndarray:
        """Observation for the robot at (x, y, theta) among boxes (n, 4, 2); robot_field from the robot."""
        geom = self.geom
        pose = np.asarray(robot_pose, dtype=np.float64)
        boxes = np.asarray(box_polygons, dtype=np.float64)
        robot_field = np.asarray(robot_field, dtype=np.float64)
        if pose.shape != (3,) or not np.isfinite(pose).all():
            raise ValueError(f"robot_pose must be 3 finite numbers (x, y, theta), got {robot_pose!r}")
        if boxes.size == 0:
            boxes = np.zeros((0, 4, 2))
        elif boxes.ndim != 3 or boxes.shape[2] != 2:
            raise ValueError(f"box_polygons must have shape (n, k, 2), got {boxes.shape}")
        if robot_field.shape != (geom.rows, geom.cols):
            raise ValueError(f"robot_field must have shape {(geom.rows, geom.cols)}, got {robot_field.shape}")
        pi, pj = (int(v) for v in geom.world_to_pixel(pose[:2]))
        oi, oj = pi - HALF_CROP, pj - HALF_CROP  # global pixel of crop (0, 0)

        # Channel 0: static crop, then boxes and robot drawn into the crop window only (one fill each).
        crop = self._seg_pad[oi + _PAD : oi + _PAD + CROP, oj + _PAD : oj + _PAD + CROP].copy()
        shift = np.array([oj, oi], dtype=np.int32)
        box_px = vertex_pixels(geom, boxes)
        robot_px = vertex_pixels(geom, robot_footprint(pose))
        for poly in box_px - shift:
            cv2.fillPoly(crop, [poly], SEG_BOX)
        cv2.fillPoly(crop, [robot_px - shift], SEG_ROBOT)
        if not self._in_window(box_px) or not self._in_window(robot_px):
            # the reference draws on the 116x116 window only: outside it the map stays obstacle
            crop *= self._window_pad[oi + _PAD : oi + _PAD + CROP, oj + _PAD : oj + _PAD + CROP]

        rows, cols, valid = rotation_source_coords(90.0 - math.degrees(pose[2]))
        obs = np.empty((4, OUT, OUT), dtype=np.uint8)
        obs[1] = self._mask
        # past the map, pixels read as obstacle (distance 0)
        flat_field = np.ascontiguousarray(robot_field).ravel()
        _gather(obs, crop, rows, cols, valid, _SEG_LUT, flat_field, self._rec_flat, oi, oj, geom.rows, geom.cols)
        return obs


def low_dim_state(
    robot_vertices: np.ndarray,
    box_centers: np.ndarray,
    robot_xy: np.ndarray,
    receptacle_center: np.ndarray,
    receptacle: np.ndarray,
) -> np.ndarray:
    """float32 (24,): robot 4 vertices, centres of the 4 boxes nearest the robot (nearest first, padded
    with the receptacle centre), receptacle 4 vertices (reference `obs_combo`); all world frame."""
    robot_vertices = np.asarray(robot_vertices, dtype=np.float64)
    boxes = np.asarray(box_centers, dtype=np.float64).reshape(-1, 2)
    robot_xy = np.asarray(robot_xy, dtype=np.float64)
    rec_c = np.asarray(receptacle_center, dtype=np.float64)
    receptacle = np.asarray(receptacle, dtype=np.float64)
    for name, arr, shape in (
        ("robot_vertices", robot_vertices, (4, 2)),
        ("robot_xy", robot_xy, (2,)),
        ("receptacle_center", rec_c, (2,)),
        ("receptacle", receptacle, (4, 2)),
    ):
        if arr.shape != shape:
            raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    order = np.argsort(np.hypot(*(boxes - robot_xy).T), kind="stable")[:4]
    nearest = np.concatenate([boxes[order], np.tile(rec_c, (4 - len(order), 1))])
    return np.concatenate([robot_vertices.ravel(), nearest.ravel(), receptacle.ravel()]).astype(np.float32)

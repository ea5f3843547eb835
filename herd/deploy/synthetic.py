"""Synthetic overhead frames of a simulator state: the camera pipeline's test input and the harness's camera mode.

Each marker is drawn at its true pose through a perspective camera (an ideal pinhole image, painted
floor first, then box tops, then the robot's plate, so higher things hide lower ones), then the lens
distortion is applied by remapping, then blur and noise. The corner tags lie on the floor at the
MarkerMap's positions, each box carries its tag on its top, the robot on its plate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from herd.deploy.camera import TAG_FAMILY, CameraModel, MarkerMap, OverheadCamera, tag_corners
from herd.deploy.scene import PoseMemory, Scene
from herd.world.config import BOX_SIZE

TEXTURE_PX_PER_M = 600  # tag textures are drawn at this resolution, then warped


def look_down(height: float, tilt_deg: float = 0.0, yaw_deg: float = 0.0, offset=(0.0, 0.0)) -> tuple:
    """(rvec, tvec) of a camera `height` m above (offset) looking down, tilted about x and turned about z."""
    down = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])  # camera x = room x, image down = room -y
    t, y = math.radians(tilt_deg), math.radians(yaw_deg)
    tilt = np.array([[1, 0, 0], [0, math.cos(t), -math.sin(t)], [0, math.sin(t), math.cos(t)]])
    yaw = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    rot = tilt @ down @ yaw.T  # room -> camera
    centre = np.array([offset[0], offset[1], height])
    return cv2.Rodrigues(rot)[0], -rot @ centre


def _texture(tag: int, tag_size: float, outer: float) -> np.ndarray:
    """A white square of edge `outer` m with the tag (black square of edge `tag_size` m) at its centre."""
    dictionary = cv2.aruco.getPredefinedDictionary(TAG_FAMILY)
    side = round(outer * TEXTURE_PX_PER_M)
    tag_px = round(tag_size * TEXTURE_PX_PER_M)
    img = np.full((side, side), 255, np.uint8)
    lo = (side - tag_px) // 2
    img[lo : lo + tag_px, lo : lo + tag_px] = cv2.aruco.generateImageMarker(dictionary, tag, tag_px)
    return img


@dataclass
class SyntheticCamera:
    """Renders frames as `model` sees the room from (rvec, tvec)."""

    model: CameraModel
    markers: MarkerMap
    rvec: np.ndarray
    tvec: np.ndarray
    blur_px: float = 0.8  # Gaussian sigma
    noise: float = 2.0  # standard deviation of pixel noise (0..255)
    _maps: tuple = field(init=False, repr=False)
    _textures: dict = field(init=False, repr=False, default_factory=dict)

    def __post_init__(self) -> None:
        w, h = self.model.size
        grid = np.stack(np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32)), -1)
        ideal = cv2.undistortPoints(
            grid.reshape(-1, 1, 2), self.model.matrix, self.model.distortion, P=self.model.matrix
        )
        ideal = ideal.reshape(h, w, 2)
        self._maps = (ideal[..., 0].copy(), ideal[..., 1].copy())

    def render(
        self, robot: np.ndarray | None, boxes: dict[int, np.ndarray], rng: np.random.Generator | None = None
    ) -> np.ndarray:
        """uint8 grey frame; `boxes` maps box id -> (x, y, angle); box ids absent from the MarkerMap are drawn blank."""
        m = self.markers
        w, h = self.model.size
        img = np.full((h, w), 110, np.uint8)
        tags = {box: tag for tag, box in m.boxes.items()}
        for tag, (x, y) in m.corners.items():
            self._paint(img, self._tex(tag, m.corner_size, m.corner_size * 1.5), (x, y, 0.0), 0.0, m.corner_size * 1.5)
        for box, pose in boxes.items():
            self._paint(img, self._tex(tags.get(box), m.object_size, BOX_SIZE), pose, m.box_height, BOX_SIZE)
        if robot is not None:
            self._paint(img, self._tex(m.robot, m.object_size, 0.45), robot, m.robot_height, 0.45)
        out = cv2.remap(img, *self._maps, cv2.INTER_LINEAR, borderValue=0)
        if self.blur_px > 0:
            out = cv2.GaussianBlur(out, (0, 0), self.blur_px)
        if self.noise > 0:
            rng = rng or np.random.default_rng(0)
            noise = rng.standard_normal(out.shape, dtype=np.float32) * np.float32(self.noise)
            out = np.clip(out + noise, 0, 255).astype(np.uint8)
        return out

    def _tex(self, tag: int | None, tag_size: float, outer: float) -> np.ndarray:
        key = (tag, tag_size, outer)
        if key not in self._textures:
            if tag is None:
                self._textures[key] = np.full((round(outer * TEXTURE_PX_PER_M),) * 2, 230, np.uint8)
            else:
                self._textures[key] = _texture(tag, tag_size, outer)
        return self._textures[key]

    def _paint(self, img: np.ndarray, tex: np.ndarray, pose, z: float, outer: float) -> None:
        """Warp the texture (its image right along the pose's heading) onto the ideal image, in its bounding box."""
        x, y, a = (float(v) for v in pose)
        c, s = math.cos(a), math.sin(a)
        local = tag_corners(outer)  # TL, TR, BR, BL of the texture
        room = local @ np.array([[c, s], [-s, c]]) + (x, y)
        pts, _ = cv2.projectPoints(np.c_[room, np.full(4, z)], self.rvec, self.tvec, self.model.matrix, None)
        pts = pts.reshape(4, 2)
        lo, hi = np.floor(pts.min(axis=0)).astype(int), np.ceil(pts.max(axis=0)).astype(int) + 1
        lo, hi = np.maximum(lo, 0), np.minimum(hi, img.shape[::-1])
        if np.any(hi <= lo):
            return
        side = tex.shape[0]
        src = np.array([(0, 0), (side, 0), (side, side), (0, side)], dtype=np.float32)
        warp = cv2.getPerspectiveTransform(src, (pts - lo).astype(np.float32))
        size = (int(hi[0] - lo[0]), int(hi[1] - lo[1]))
        patch = cv2.warpPerspective(tex, warp, size, flags=cv2.INTER_AREA)
        mask = cv2.warpPerspective(np.full_like(tex, 255), warp, size, flags=cv2.INTER_NEAREST)
        view = img[lo[1] : hi[1], lo[0] : hi[0]]
        view[mask > 0] = patch[mask > 0]


class CameraPoseSource:
    """The harness's camera mode: render the true state, locate the markers, remember what was not seen."""

    def __init__(self, synthetic: SyntheticCamera, camera: OverheadCamera) -> None:
        self.synthetic, self.camera, self.memory = synthetic, camera, PoseMemory()

    def __call__(self, robot, rng: np.random.Generator) -> Scene:
        """`robot`: a herd.deploy.sim_robot.SimRobot (its true poses and its clock)."""
        pose, boxes = robot.truth()
        frame = self.synthetic.render(pose, boxes, rng)
        return self.memory.update(robot.now(), *self.camera.locate(frame))

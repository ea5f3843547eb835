"""An overhead camera as the pose source: AprilTag 36h11 markers through OpenCV's aruco module.

Calibration: intrinsics and distortion from an OpenCV calibration file (`camera_matrix`,
`distortion_coefficients`, as OpenCV's calibration sample writes them). Extrinsics: every frame, the
markers at the room's corners (flat on the floor, at known room positions) give the camera's pose by
solvePnP; each other marker's corners are then undistorted and cast as rays onto the plane of its own
height (a box top, the robot's top plate), so markers at different heights need no separate homography.
A marker's pose is the least-squares rigid fit of its 4 corners: its image's right edge points along the
object's heading (+x), its image's up along +y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

TAG_FAMILY = cv2.aruco.DICT_APRILTAG_36h11


@dataclass(frozen=True)
class CameraModel:
    """Pinhole intrinsics (3x3), OpenCV distortion coefficients, image size (width, height) in pixels."""

    matrix: np.ndarray
    distortion: np.ndarray
    size: tuple[int, int]

    @classmethod
    def load(cls, path: str | Path) -> CameraModel:
        """Read an OpenCV calibration file (YAML or XML): camera_matrix, distortion_coefficients, image size."""
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"no camera calibration file at {path}")
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
        try:
            matrix, dist = fs.getNode("camera_matrix").mat(), fs.getNode("distortion_coefficients").mat()
            width, height = fs.getNode("image_width").real(), fs.getNode("image_height").real()
        finally:
            fs.release()
        if matrix is None or matrix.shape != (3, 3) or dist is None:
            raise ValueError(f"{path}: needs a 3x3 camera_matrix and distortion_coefficients (OpenCV's calibration)")
        return cls(matrix.astype(np.float64), dist.reshape(-1).astype(np.float64), (int(width), int(height)))

    def save(self, path: str | Path) -> None:
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
        fs.write("image_width", self.size[0])
        fs.write("image_height", self.size[1])
        fs.write("camera_matrix", self.matrix)
        fs.write("distortion_coefficients", self.distortion.reshape(1, -1))
        fs.release()


@dataclass(frozen=True)
class MarkerMap:
    """Which tag is what: corner tags at known room (x, y) centres on the floor, the robot's, one per box."""

    corners: dict[int, tuple[float, float]]  # tag id -> centre (x, y) on the floor, image right along +x
    robot: int
    boxes: dict[int, int]  # tag id -> box id
    corner_size: float = 0.3  # tag edge (the black square), metres
    object_size: float = 0.3
    box_height: float = 0.44  # the plane of each box's tag: its top
    robot_height: float = 0.3

    def __post_init__(self) -> None:
        ids = [*self.corners, self.robot, *self.boxes]
        if len(ids) != len(set(ids)):
            raise ValueError(f"marker ids must be distinct, got {sorted(ids)}")
        if len(self.corners) < 3:
            raise ValueError(f"at least 3 corner markers are needed for the camera's pose, got {len(self.corners)}")

    def corner_points(self, tag: int) -> np.ndarray:
        """(4, 3) room-frame corners of a corner tag, in aruco's order (its image's TL, TR, BR, BL)."""
        x, y = self.corners[tag]
        return np.c_[tag_corners(self.corner_size) + (x, y), np.zeros(4)]


def tag_corners(size: float) -> np.ndarray:
    """(4, 2) corners of a tag of edge `size` in its object's frame, in aruco's order TL, TR, BR, BL."""
    h = size / 2
    return np.array([(-h, h), (h, h), (h, -h), (-h, -h)], dtype=np.float64)


def rigid_fit(local: np.ndarray, measured: np.ndarray) -> np.ndarray:
    """(x, y, theta) of the 2D rotation and translation that best map `local` points onto `measured` ones."""
    lc, mc = local.mean(axis=0), measured.mean(axis=0)
    a, b = local - lc, measured - mc
    theta = math.atan2(float(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])), float(np.sum(a * b)))
    c, s = math.cos(theta), math.sin(theta)
    centre = mc - np.array([[c, -s], [s, c]]) @ lc
    return np.array([centre[0], centre[1], theta])


@dataclass
class OverheadCamera:
    """frame -> (robot pose or None, {box id: pose}) in the room frame."""

    model: CameraModel
    markers: MarkerMap
    detector: cv2.aruco.ArucoDetector = field(init=False)

    def __post_init__(self) -> None:
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        self.detector = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(TAG_FAMILY), params)

    def locate(self, frame: np.ndarray) -> tuple[np.ndarray | None, dict[int, np.ndarray]]:
        """Poses of what the frame shows; the robot is None when its tag (or the camera's pose) is not found."""
        gray = frame if frame.ndim == 2 else cv2.cvtColor(frame, cv2.COLOR_RGB2GRAY)
        corners, ids, _ = self.detector.detectMarkers(gray)
        seen = (
            {}
            if ids is None
            else {int(i): c.reshape(4, 2).astype(np.float64) for i, c in zip(ids.ravel(), corners, strict=True)}
        )
        pose = self._camera_pose(seen)
        if pose is None:
            return None, {}
        m = self.markers
        robot = self._object_pose(seen[m.robot], m.robot_height, pose) if m.robot in seen else None
        boxes = {box: self._object_pose(seen[tag], m.box_height, pose) for tag, box in m.boxes.items() if tag in seen}
        return robot, boxes

    def _camera_pose(self, seen: dict[int, np.ndarray]) -> tuple[np.ndarray, np.ndarray] | None:
        """(R, camera centre) in the room frame from the corner tags seen (3 or more), else None."""
        tags = [t for t in self.markers.corners if t in seen]
        if len(tags) < 3:
            return None
        world = np.concatenate([self.markers.corner_points(t) for t in tags])
        image = np.concatenate([seen[t] for t in tags])
        ok, rvec, tvec = cv2.solvePnP(world, image, self.model.matrix, self.model.distortion, flags=cv2.SOLVEPNP_SQPNP)
        if not ok:
            return None
        ok, rvec, tvec = cv2.solvePnP(
            world, image, self.model.matrix, self.model.distortion, rvec, tvec, True, cv2.SOLVEPNP_ITERATIVE
        )
        rot = cv2.Rodrigues(rvec)[0]
        return rot, (-rot.T @ tvec).ravel()

    def _object_pose(self, pixels: np.ndarray, height: float, pose: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        rot, centre = pose
        rays = cv2.undistortPoints(pixels.reshape(-1, 1, 2), self.model.matrix, self.model.distortion).reshape(-1, 2)
        dirs = (rot.T @ np.c_[rays, np.ones(len(rays))].T).T  # camera rays in the room frame
        scale = (height - centre[2]) / dirs[:, 2]
        points = centre[:2] + dirs[:, :2] * scale[:, None]
        return rigid_fit(tag_corners(self.markers.object_size), points)

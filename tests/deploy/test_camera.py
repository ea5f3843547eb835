"""The overhead camera: poses from synthetic frames of simulator states within 1 cm and 1 degree."""

import math

import numpy as np
import pytest

from herd.deploy.camera import CameraModel, MarkerMap, OverheadCamera
from herd.deploy.scene import PoseMemory
from herd.deploy.synthetic import SyntheticCamera, look_down
from herd.world import BoxDeliveryWorld

CORNERS = {0: (-5.3, 2.8), 1: (5.3, -2.8), 2: (-5.3, -2.8), 3: (5.3, 2.8)}  # on the floor outside the walls
MARKERS = MarkerMap(CORNERS, robot=10, boxes={20 + i: i for i in range(10)}, object_size=0.36)


@pytest.fixture(scope="module")
def cameras():
    """A distorted, tilted, turned, off-centre camera with blur and noise; and the pipeline reading it."""
    k = np.array([[800.0, 0, 955], [0, 805.0, 545], [0, 0, 1]])
    model = CameraModel(k, np.array([-0.12, 0.03, 0.001, -0.001, 0.0]), (1920, 1080))
    rvec, tvec = look_down(6.0, tilt_deg=4, yaw_deg=2, offset=(0.2, -0.1))
    return SyntheticCamera(model, MARKERS, rvec, tvec, blur_px=0.8, noise=2.0), OverheadCamera(model, MARKERS)


def states():
    for seed in (1, 4):
        world = BoxDeliveryWorld()
        world.reset(seed)
        rng = np.random.default_rng(seed)
        for _ in range(2):
            world.step(action=int(rng.integers(9216)))
        yield world.robot_pose, dict(zip(world.scene.box_ids, world.scene.box_poses(), strict=True))


def errors(found: np.ndarray, true: np.ndarray, symmetry: float) -> tuple[float, float]:
    """(metres, degrees) apart; headings compared modulo `symmetry` (a square box looks the same turned 90)."""
    d = (found[2] - true[2] + symmetry / 2) % symmetry - symmetry / 2
    return float(np.hypot(*(found[:2] - true[:2]))), math.degrees(abs(d))


def cover(frame: np.ndarray, cameras, xy, z: float, radius_m: float) -> np.ndarray:
    """Paint a grey disc over what lies at room point (x, y, z): an arm, a lamp's glare, a dirty lens."""
    import cv2

    syn = cameras[0]
    px, _ = cv2.projectPoints(np.array([[*xy, z]]), syn.rvec, syn.tvec, syn.model.matrix, syn.model.distortion)
    frame = frame.copy()
    cv2.circle(frame, tuple(int(v) for v in px.ravel()), int(radius_m * 800 / 6), 100, -1)
    return frame


def test_poses_from_synthetic_frames_are_within_1_cm_and_1_degree(cameras) -> None:
    syn, cam = cameras
    worst = [0.0, 0.0]
    for robot, boxes in states():
        found_robot, found = cam.locate(syn.render(robot, boxes, np.random.default_rng(0)))
        assert found_robot is not None and set(found) == set(boxes)
        pairs = [(found_robot, robot, 2 * math.pi)] + [(found[k], boxes[k], math.pi / 2) for k in boxes]
        for got, true, symmetry in pairs:
            dist, deg = errors(got, true, symmetry)
            worst = [max(worst[0], dist), max(worst[1], deg)]
    assert worst[0] < 0.01 and worst[1] < 1.0, f"worst error {worst[0] * 100:.2f} cm, {worst[1]:.2f} deg"


def test_an_occluded_box_keeps_its_last_pose_an_unseen_robot_has_none_a_missing_corner_is_tolerated(cameras) -> None:
    syn, cam = cameras
    robot, boxes = next(states())
    memory = PoseMemory()
    first = syn.render(robot, boxes)
    memory.update(0.0, *cam.locate(first))
    hidden = min(boxes)
    frame = cover(first, cameras, boxes[hidden][:2], MARKERS.box_height, 0.3)
    frame = cover(frame, cameras, CORNERS[2], 0.0, 0.35)  # one corner marker gone: three still fix the camera
    frame = cover(frame, cameras, robot[:2], MARKERS.robot_height, 0.35)
    seen_robot, seen = cam.locate(frame)
    assert seen_robot is None and hidden not in seen and len(seen) == len(boxes) - 1
    for k in seen:
        assert errors(seen[k], boxes[k], math.pi / 2)[0] < 0.01
    scene = memory.update(0.5, seen_robot, seen)
    assert scene.robot is None and scene.robot_age == pytest.approx(0.5)
    assert (
        scene.box_ages[hidden] == pytest.approx(0.5)
        and errors(scene.boxes[hidden], boxes[hidden], math.pi / 2)[0] < 0.01
    )
    no_corners = cover(cover(first, cameras, CORNERS[0], 0.0, 0.35), cameras, CORNERS[1], 0.0, 0.35)
    assert cam.locate(cover(no_corners, cameras, CORNERS[2], 0.0, 0.35)) == (None, {})  # one corner left: no pose


def test_calibration_file_round_trip_and_errors(tmp_path, cameras) -> None:
    model = cameras[0].model
    model.save(tmp_path / "camera.yaml")
    loaded = CameraModel.load(tmp_path / "camera.yaml")
    np.testing.assert_allclose(loaded.matrix, model.matrix)
    np.testing.assert_allclose(loaded.distortion, model.distortion)
    assert loaded.size == model.size
    with pytest.raises(FileNotFoundError, match="no camera calibration file"):
        CameraModel.load(tmp_path / "missing.yaml")
    (tmp_path / "bad.yaml").write_text("%YAML:1.0\n---\nimage_width: 10\n")
    with pytest.raises(ValueError, match="needs a 3x3 camera_matrix"):
        CameraModel.load(tmp_path / "bad.yaml")
    with pytest.raises(ValueError, match="marker ids must be distinct"):
        MarkerMap(CORNERS, robot=0, boxes={})


def test_the_harness_runs_the_loop_on_rendered_frames(cameras) -> None:
    from herd.deploy.loop import DeployLoop
    from herd.deploy.scene import Room
    from herd.deploy.sim_robot import SimRobot
    from herd.deploy.synthetic import CameraPoseSource
    from herd.deploy.tracker import TrackerSettings
    from herd.evaluation.shipped import REPO, SAM
    from herd.policies.registry import load_policy
    from herd.world import WorldConfig

    if not (REPO / SAM.source / "state.pt").is_file():
        pytest.skip("needs the shipped checkpoints")
    small = CameraModel(
        np.array([[400.0, 0, 480], [0, 400.0, 270], [0, 0, 1]]), np.array([-0.1, 0.02, 0, 0, 0]), (960, 540)
    )
    syn = cameras[0]
    source = CameraPoseSource(SyntheticCamera(small, MARKERS, syn.rvec, syn.tvec), OverheadCamera(small, MARKERS))
    tracker = TrackerSettings(rate_hz=5.0)
    robot = SimRobot(WorldConfig(), 0, tracker.period, frames=source)
    res = DeployLoop(load_policy(REPO / SAM.source), Room.named("small_empty"), tracker).run(robot, 2.0)
    assert res.stop_reason == "time" and res.decisions == 1 and res.stale_stops == 0
    seen = robot.read_poses()
    assert errors(seen.robot, robot.truth()[0], 2 * math.pi)[0] < 0.05  # a frame old (latency 0): within a tick's drive

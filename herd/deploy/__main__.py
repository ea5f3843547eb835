"""python -m herd.deploy CHECKPOINT: the paper's real-world protocol, in the sim-to-real harness or in a lab.

N trials of T_max minutes of robot time each. By default in the harness's rooms (the evaluation
protocol's seeded rooms of the layout), the robot driven by velocity commands at the TurtleBot3
Burger's limits and seen through noisy, late poses; prints the boxes delivered per trial and writes
trials.json (and GIFs). With --ros HOST:PORT the robot is a real one behind rosbridge: poses from ROS
topics, or from herd's camera pipeline with --camera/--markers/--video. Ctrl-C is the operator's stop.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np
import torch

from herd.deploy.loop import DeployLoop, SafetySettings
from herd.deploy.scene import Room
from herd.deploy.sim_robot import HarnessSettings, SimRobot
from herd.deploy.tracker import TrackerSettings
from herd.envs.factory import resolve_env_config
from herd.policies.registry import load_policy
from herd.world.render import VideoWriter


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="python -m herd.deploy", description=__doc__.splitlines()[0])
    p.add_argument("checkpoint", help="a checkpoint folder (a run, its checkpoints/best, a shipped one)")
    p.add_argument("--layout", default="small_empty", help="the room (a layout whose obstacles are fixed)")
    p.add_argument("--trials", type=int, default=5)
    p.add_argument("--minutes", type=float, default=25.0, help="T_max: robot time per trial")
    p.add_argument("--seed", type=int, default=0, help="seeds the rooms (as herd.evaluate) and the pose noise")
    p.add_argument("--box-wall-friction", type=float, default=1.0, help="the simulator's: 1.0")
    p.add_argument("--box-floor-friction", type=float, default=0.0, help="the simulator's: 0 (none)")
    p.add_argument("--pose-noise-m", type=float, default=0.005)
    p.add_argument("--pose-noise-deg", type=float, default=0.5)
    p.add_argument("--latency-s", type=float, default=0.1)
    p.add_argument("--rate-hz", type=float, default=10.0, help="control rate of the path tracker")
    p.add_argument("--out", type=Path, default=None, help="write trials.json here (and --gif frames)")
    p.add_argument("--gif", type=int, default=0, help="render the first N trials to GIFs in --out")
    p.add_argument("--gif-every-s", type=float, default=10.0, help="robot seconds between GIF frames")
    p.add_argument("--threads", type=int, default=1, help="torch threads")
    lab = p.add_argument_group("a real robot (docs/deploy.md)")
    lab.add_argument("--ros", default=None, help="HOST:PORT of a rosbridge server: drive a real robot")
    lab.add_argument("--boxes", type=int, default=10, help="box ids 0..N-1 (their pose topics with --ros alone)")
    lab.add_argument("--camera", type=Path, default=None, help="OpenCV calibration file: poses from this camera")
    lab.add_argument("--markers", type=Path, default=None, help="marker layout YAML (herd.deploy.lab)")
    lab.add_argument("--video", default="0", help="cv2.VideoCapture source: a device number or a URL")
    args = p.parse_args(argv)
    if args.trials < 1 or not (math.isfinite(args.minutes) and args.minutes > 0):
        p.error("--trials must be positive and --minutes a positive number")
    if args.gif and args.out is None:
        p.error("--gif needs --out")
    if (args.camera is None) != (args.markers is None) or (args.camera is not None and args.ros is None):
        p.error("--camera and --markers go together, with --ros for the velocities")
    if args.ros is not None and (args.gif or ":" not in args.ros):
        p.error("--ros takes HOST:PORT, and a real robot makes no GIFs")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    torch.set_num_threads(args.threads)
    policy = load_policy(args.checkpoint)
    room = Room.named(args.layout)
    world_cfg, _, _ = resolve_env_config(policy.config, layout=args.layout)
    tracker = TrackerSettings.from_controller(world_cfg.controller, rate_hz=args.rate_hz)
    harness = HarnessSettings(
        box_wall_friction=args.box_wall_friction,
        box_floor_friction=args.box_floor_friction,
        pose_noise_m=args.pose_noise_m,
        pose_noise_deg=args.pose_noise_deg,
        latency_s=args.latency_s,
    )
    loop = DeployLoop(policy, room, tracker, SafetySettings())
    rows = []
    stop = _operator_stop()
    lab_robot = _lab_robot(args) if args.ros else None
    for trial in range(args.trials):
        robot = lab_robot
        if robot is None:
            robot = SimRobot(
                world_cfg, args.seed, tracker.period, harness, noise_seed=args.seed * 1000 + trial, episode=trial
            )
        writer = None
        if trial < args.gif:
            args.out.mkdir(parents=True, exist_ok=True)
            writer = VideoWriter(args.out / f"trial{trial:02d}.gif", fps=8)
        on_tick = _frames(writer, args.gif_every_s)
        start = time.perf_counter()
        try:
            res = loop.run(robot, args.minutes * 60, operator_stop=stop, on_tick=on_tick)
        finally:
            if args.ros:
                robot.stop()
        if writer is not None:
            writer.append(robot.world.render())
            writer.close()
        row = {
            "trial": trial,
            "boxes": res.boxes,
            "boxes_simulator": getattr(robot, "boxes_total", None),
            "of": res.boxes_in_room,
            "minutes": res.seconds / 60,
            "stop": res.stop_reason,
            "decisions": res.decisions,
            "paths": res.kinds,
            "deliveries_s": res.deliveries,
            "odometry_m": getattr(robot, "odometry", float("nan")),
            "cpu_s": time.perf_counter() - start,
        }
        rows.append(row)
        if args.out is not None:  # after every trial, so a stopped run keeps the trials it finished
            _write(args, rows)
        print(
            f"trial {trial}: {res.boxes} of {res.boxes_in_room} boxes in {res.seconds / 60:.1f} min "
            f"({res.stop_reason}; {res.decisions} decisions {res.kinds}; {row['odometry_m']:.0f} m; "
            f"{row['cpu_s']:.0f} s)",
            flush=True,
        )
    boxes = np.array([r["boxes"] for r in rows], dtype=float)
    se = boxes.std(ddof=1) / math.sqrt(len(boxes)) if len(boxes) > 1 else float("nan")
    print(f"mean {boxes.mean():.2f} ± {se:.2f} (SE) boxes over {len(rows)} trials of {args.minutes:g} min")
    return 0


def _write(args: argparse.Namespace, rows: list[dict]) -> None:
    args.out.mkdir(parents=True, exist_ok=True)
    record = {"args": {k: str(v) for k, v in vars(args).items()}, "trials": rows}
    tmp = args.out / "trials.json.tmp"
    tmp.write_text(json.dumps(record, indent=1) + "\n")
    tmp.replace(args.out / "trials.json")


def _operator_stop():
    """Ctrl-C asks the loop to stop the robot and end the trial (a second Ctrl-C interrupts at once)."""
    pressed = threading.Event()

    def handler(signum, frame):
        if pressed.is_set():
            raise KeyboardInterrupt
        pressed.set()

    signal.signal(signal.SIGINT, handler)
    return pressed.is_set


def _lab_robot(args: argparse.Namespace):
    from herd.deploy.ros import RosRobot

    host, port = args.ros.rsplit(":", 1)
    ros = RosRobot(host, int(port), range(args.boxes))
    if args.camera is None:
        return ros
    import cv2

    from herd.deploy.camera import CameraModel, OverheadCamera
    from herd.deploy.lab import CameraPoses, LabRobot, load_markers

    video = cv2.VideoCapture(int(args.video) if args.video.isdigit() else args.video)
    if not video.isOpened():
        raise SystemExit(f"cannot open video source {args.video!r}")
    camera = OverheadCamera(CameraModel.load(args.camera), load_markers(args.markers))
    return LabRobot(CameraPoses(video, camera), ros)


def _frames(writer: VideoWriter | None, every_s: float):
    if writer is None:
        return None
    due = [0.0]

    def on_tick(robot: SimRobot, t: float) -> None:
        if t >= due[0]:
            writer.append(robot.world.render())
            due[0] += every_s

    return on_tick


if __name__ == "__main__":
    sys.exit(main())

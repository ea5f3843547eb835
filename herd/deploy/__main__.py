"""python -m herd.deploy CHECKPOINT: the paper's real-world protocol in the sim-to-real harness.

N trials of T_max minutes of robot time each, in the harness's rooms (the evaluation protocol's seeded
rooms of the layout), the robot driven by velocity commands at the TurtleBot3 Burger's limits and seen
through noisy, late poses; prints the boxes delivered per trial and writes trials.json (and a GIF).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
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
    args = p.parse_args(argv)
    if args.trials < 1 or not (math.isfinite(args.minutes) and args.minutes > 0):
        p.error("--trials must be positive and --minutes a positive number")
    if args.gif and args.out is None:
        p.error("--gif needs --out")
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
    for trial in range(args.trials):
        robot = SimRobot(
            world_cfg, args.seed, tracker.period, harness, noise_seed=args.seed * 1000 + trial, episode=trial
        )
        writer = None
        if trial < args.gif:
            args.out.mkdir(parents=True, exist_ok=True)
            writer = VideoWriter(args.out / f"trial{trial:02d}.gif", fps=8)
        on_tick = _frames(writer, args.gif_every_s)
        start = time.perf_counter()
        res = loop.run(robot, args.minutes * 60, on_tick=on_tick)
        if writer is not None:
            writer.append(robot.world.render())
            writer.close()
        row = {
            "trial": trial,
            "boxes": res.boxes,
            "boxes_simulator": robot.boxes_total,
            "of": res.boxes_in_room,
            "minutes": res.seconds / 60,
            "stop": res.stop_reason,
            "decisions": res.decisions,
            "paths": res.kinds,
            "deliveries_s": res.deliveries,
            "odometry_m": robot.odometry,
            "cpu_s": time.perf_counter() - start,
        }
        rows.append(row)
        print(
            f"trial {trial}: {res.boxes} of {res.boxes_in_room} boxes in {res.seconds / 60:.1f} min "
            f"({res.stop_reason}; {res.decisions} decisions {res.kinds}; {robot.odometry:.0f} m; {row['cpu_s']:.0f} s)",
            flush=True,
        )
    boxes = np.array([r["boxes"] for r in rows], dtype=float)
    se = boxes.std(ddof=1) / math.sqrt(len(boxes)) if len(boxes) > 1 else float("nan")
    print(f"mean {boxes.mean():.2f} ± {se:.2f} (SE) boxes over {len(rows)} trials of {args.minutes:g} min")
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        record = {"args": {k: str(v) for k, v in vars(args).items()}, "trials": rows}
        (args.out / "trials.json").write_text(json.dumps(record, indent=1) + "\n")
    return 0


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

"""`make demo`: one short episode of the world with a scripted pusher, rendered to a video, with its statistics.

    python -m herd.demo --layout small_columns --steps 25 --policy greedy --out outputs/demo/episode.gif

It shows the simulator at work without any training (`make run` is the end-to-end job).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from herd.policies.scripted_pusher import ScriptedPusher
from herd.world import BoxDeliveryWorld
from herd.world.config import NUM_ACTIONS
from herd.world.layout import LAYOUT_NAMES, MIXED_LAYOUTS
from herd.world.render import VideoWriter


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(
        prog="python -m herd.demo", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--layout", default="small_columns", choices=[*LAYOUT_NAMES, *MIXED_LAYOUTS])
    parser.add_argument("--steps", type=int, default=25, help="decision steps at most")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--policy", default="greedy", choices=["greedy", "random"])
    parser.add_argument("--out", type=Path, default=Path("outputs/demo/episode.gif"), help=".gif or .mp4")
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error(f"--steps must be positive, got {args.steps}")
    world = BoxDeliveryWorld({"layout": args.layout}, seed=args.seed)
    world.reset()
    rng = np.random.default_rng(args.seed)
    greedy = ScriptedPusher()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    totals = {"reward": 0.0, "robot_distance": 0.0, "odometry": 0.0, "boxes": 0, "steps": 0}
    start = time.perf_counter()
    with VideoWriter(args.out, fps=4) as video:
        video.append(world.render())
        for _ in range(args.steps):
            if args.policy == "greedy":
                r = world.step(path=greedy(world))
            else:
                r = world.step(int(rng.integers(0, NUM_ACTIONS)))
            video.append(world.render(path=r.path))
            totals["reward"] += r.reward
            totals["robot_distance"] += r.robot_distance
            totals["odometry"] += r.odometry
            totals["boxes"] = r.boxes_total
            totals["steps"] += 1
            if r.terminated or r.truncated:
                break
    seconds = time.perf_counter() - start
    print(f"layout {world.layout.name}  policy {args.policy}  seed {args.seed}")
    print(f"steps {totals['steps']}  boxes delivered {totals['boxes']}/{world.layout.num_boxes}")
    print(f"robot distance {totals['robot_distance']:.1f} m (odometer {totals['odometry']:.1f} m)")
    print(f"reward {totals['reward']:.2f}  wall time {seconds:.1f} s  video {args.out}")
    return totals


if __name__ == "__main__":
    main()

"""Task statistics of a fixed scripted policy at several physics step sizes (the dt fidelity check).

    python -m herd.bench.fidelity --layout small_empty --episodes 30 --steps 40 --dt 0.002 0.01 --json

For each dt: boxes delivered and robot distance per episode, box displacement per push step, with their
standard errors, so a larger default dt can be justified (or not) by measurement. The fixed policy is
the scripted greedy pusher or seeded uniform random spatial actions (the reference benchmark protocol).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from herd.policies.scripted_pusher import ScriptedPusher
from herd.world.config import NUM_ACTIONS
from herd.world.world import BoxDeliveryWorld


def run(
    layout: str, dt: float, episodes: int, steps: int, iterations: int, policy_name: str = "greedy", skip: bool = True
) -> dict:
    greedy = ScriptedPusher()
    boxes, distance, pushes = [], [], []
    start = time.perf_counter()
    for episode in range(episodes):
        physics = {"dt": dt, "iterations": iterations, "skip_free_motion": skip}
        world = BoxDeliveryWorld({"layout": layout, "physics": physics})
        world.reset(seed=episode)
        actions = np.random.default_rng(episode).integers(0, NUM_ACTIONS, size=steps)
        delivered = driven = 0.0
        for t in range(steps):
            before = world.scene.box_poses()[:, :2]
            ids = list(world.scene.box_ids)
            r = world.step(path=greedy(world)) if policy_name == "greedy" else world.step(int(actions[t]))
            after = dict(zip(world.scene.box_ids, world.scene.box_poses()[:, :2], strict=True))
            moved = [np.linalg.norm(after[i] - b) for i, b in zip(ids, before, strict=True) if i in after]
            moved = max(moved, default=0.0)
            if moved > 0.05:
                pushes.append(moved)
            delivered += r.boxes_delivered
            driven += r.robot_distance
            if r.terminated or r.truncated:
                break
        boxes.append(delivered)
        distance.append(driven)
    seconds = time.perf_counter() - start

    def stat(values: list[float]) -> tuple[float, float]:
        v = np.asarray(values, dtype=float)
        return round(float(v.mean()), 4), round(float(v.std(ddof=1) / np.sqrt(len(v))) if len(v) > 1 else 0.0, 4)

    return {
        "layout": layout,
        "policy": policy_name,
        "dt": dt,
        "iterations": iterations,
        "skip_free_motion": skip,
        "episodes": episodes,
        "steps": steps,
        "boxes_per_episode": stat(boxes),
        "distance_per_episode": stat(distance),
        "push_displacement": stat(pushes),
        "pushes": len(pushes),
        "seconds": round(seconds, 2),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--layout", action="append", help="repeatable; default small_empty")
    parser.add_argument("--dt", type=float, nargs="+", default=[0.002, 0.01])
    parser.add_argument("--iterations", type=int, default=10, help="pymunk solver iterations")
    parser.add_argument("--episodes", type=int, default=30)
    parser.add_argument("--steps", type=int, default=40, help="decision steps per episode at most")
    parser.add_argument("--no-skip", action="store_true", help="physics.skip_free_motion=false (pymunk every step)")
    parser.add_argument("--policy", default="greedy", choices=["greedy", "random"], help="the fixed policy")
    parser.add_argument("--json", action="store_true", help="one JSON line per (layout, dt)")
    args = parser.parse_args()
    if args.episodes < 1 or args.steps < 1:
        parser.error("--episodes and --steps must be positive")
    for layout in args.layout or ["small_empty"]:
        for dt in args.dt:
            row = run(layout, dt, args.episodes, args.steps, args.iterations, args.policy, not args.no_skip)
            if args.json:
                print(json.dumps(row), flush=True)
            else:
                print(
                    f"{layout:14s} dt={dt:<6} boxes {row['boxes_per_episode'][0]:.2f}±{row['boxes_per_episode'][1]:.2f}"
                    f"  distance {row['distance_per_episode'][0]:.1f}±{row['distance_per_episode'][1]:.1f} m"
                    f"  push {row['push_displacement'][0]:.3f}±{row['push_displacement'][1]:.3f} m ({row['pushes']})"
                    f"  [{row['seconds']} s]",
                    flush=True,
                )


if __name__ == "__main__":
    main()

"""Straight 32-waypoint paths through a column, executed raw and after the feasibility pipeline.

For each seeded room of `small_columns` / `large_columns` and each column with a free goal 1.4 m behind it
(straight line blocked in the thin c-space, no box on it), the world follows the raw line and the pipeline's
path from the same restored state. Prints one JSON line per (layout, mode) with the counts.
Usage: python experiments/feasibility/through_columns.py --seeds 0-99 [--moving-threshold 0.15]
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from herd.world import BoxDeliveryWorld
from herd.world.actions import path_pushes_box
from herd.world.feasibility import feasible_path, segment_is_free


def cases(world: BoxDeliveryWorld):
    layout, robot = world.layout, world.robot_pose[:2].copy()
    for column in layout.columns:
        centre = column.mean(axis=0)
        goal = centre + 1.4 * (centre - robot) / np.hypot(*(centre - robot))
        if abs(goal[0]) > layout.room_length / 2 - 0.8 or abs(goal[1]) > layout.room_width / 2 - 0.8:
            continue
        i, j = world.geom.world_to_pixel(goal)
        if not world.cspaces.free[i, j] or segment_is_free(world.planner, robot, goal):
            continue
        if not path_pushes_box(np.stack([robot, goal]), world.scene.box_vertices()):
            yield robot, goal


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0-99", help="first-last, inclusive")
    ap.add_argument("--moving-threshold", type=float, default=0.6, help="controller.waypoint_moving_threshold (m)")
    args = ap.parse_args()
    config = {"controller": {"waypoint_moving_threshold": args.moving_threshold}}
    lo, hi = (int(s) for s in args.seeds.split("-"))
    for layout in ("small_columns", "large_columns"):
        stats = {
            m: dict.fromkeys(("cases", "collision_any", "collision_last", "finished", "at_goal"), 0)
            for m in ("raw", "feasible")
        }
        extra = dict.fromkeys(("projected", "pruned", "repaired", "dropped", "blocked"), 0)
        for seed in range(lo, hi + 1):
            world = BoxDeliveryWorld({"layout": layout, **config})
            world.reset(seed)
            snap = world.snapshot()
            for robot, goal in list(cases(world)):
                raw = np.linspace(robot, goal, 32)
                fp = feasible_path(world, raw)
                for k in extra:
                    extra[k] += getattr(fp, k)
                for mode, path in (("raw", raw), ("feasible", fp.path)):
                    world.restore(snap)
                    r = world.step(path=path)
                    s = stats[mode]
                    s["cases"] += 1
                    s["collision_any"] += r.collision_any
                    s["collision_last"] += r.collision
                    s["finished"] += r.stop_reason == "finished"
                    s["at_goal"] += bool(np.hypot(*(r.obs["robot_pose"][:2] - goal)) < 0.6)
                world.restore(snap)
        for mode, s in stats.items():
            row = {"layout": layout, "seeds": args.seeds, "moving_threshold": args.moving_threshold, "mode": mode, **s}
            if mode == "feasible":
                row["pipeline_totals"] = extra
            print(json.dumps(row))


if __name__ == "__main__":
    main()

"""How exact is skipping pymunk during free motion? One decision step with and without, same history.

    python -m herd.bench.free_motion --layout small_empty --layout large_columns --episodes 4 --steps 10

For each step t of seeded random-action episodes, two worlds replay the same first t steps (skipping on),
then take step t with `physics.skip_free_motion` on and off. Prints percentiles of the largest robot
and box position differences between the two, one JSON line per layout.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from herd.world.world import BoxDeliveryWorld


def _world_after(layout: str, seed: int, actions: np.ndarray, skip_last: bool) -> BoxDeliveryWorld | None:
    world = BoxDeliveryWorld({"layout": layout})
    world.reset(seed=seed)
    for a in actions[:-1]:
        r = world.step(int(a))
        if r.terminated or r.truncated:
            return None
    world.config.physics.skip_free_motion = skip_last
    world.step(int(actions[-1]))
    return world


def compare(layout: str, episodes: int, steps: int) -> dict:
    robot, boxes = [], []
    for ep in range(episodes):
        actions = np.random.default_rng(100 + ep).integers(0, 9216, size=steps)
        for t in range(1, steps + 1):
            a = _world_after(layout, ep, actions[:t], True)
            b = _world_after(layout, ep, actions[:t], False)
            if a is None or b is None:
                break
            robot.append(float(np.abs(a.scene.robot_pose - b.scene.robot_pose).max()))
            if len(a.scene.boxes) == len(b.scene.boxes):
                boxes.append(float(np.abs(a.scene.box_poses()[:, :2] - b.scene.box_poses()[:, :2]).max()))
            else:
                boxes.append(float("inf"))  # a delivery happened in one and not the other
    q = (50, 75, 90, 100)
    return {
        "layout": layout,
        "steps_compared": len(robot),
        "robot_max_diff_m": dict(zip(map(str, q), np.percentile(robot, q).tolist(), strict=True)),
        "box_max_diff_m": dict(zip(map(str, q), np.percentile(boxes, q).tolist(), strict=True)),
        "steps_identical": int(sum(r == 0 and b == 0 for r, b in zip(robot, boxes, strict=True))),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--layout", action="append", help="repeatable; default small_empty")
    parser.add_argument("--episodes", type=int, default=4)
    parser.add_argument("--steps", type=int, default=10)
    args = parser.parse_args()
    if args.episodes < 1 or args.steps < 1:
        parser.error("--episodes and --steps must be positive")
    for layout in args.layout or ["small_empty"]:
        print(json.dumps(compare(layout, args.episodes, args.steps)), flush=True)


if __name__ == "__main__":
    main()

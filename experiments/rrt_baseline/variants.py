"""Variants of the `rrt` baseline on the same rooms, for the README beside it (not policy types).

    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python experiments/rrt_baseline/variants.py straight
    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python experiments/rrt_baseline/variants.py obstacle
    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python experiments/rrt_baseline/variants.py rrt --out /tmp/rrt_again

`straight`: what the authors' code as committed runs (their planner reads the free map as an obstacle
map, so it always returns its fallback, a straight line robot -> goal, before the feasibility functions).
`obstacle`: RRT* with boxes as forbidden discs of radius box_radius + robot_radius instead of push costs.
`rrt`: `--policy-type rrt` itself again (its planner counters, and a check that it replays identically).
All keep everything else of `--policy-type rrt`: the HeRD seed-0 Q-network, routing, seeds, rooms.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from herd.evaluation.plan import prepare
from herd.io.threads import set_threads
from herd.policies.rrt_path import make_rrt_policy
from herd.policies.rrt_star import RRTStarSettings

CHECKPOINT = "experiments/tables_lite/runs/herd_seed0/checkpoints/best"
LAYOUTS = ["small_empty", "small_columns", "large_columns", "large_divider"]
HERE = Path(__file__).resolve().parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("variant", choices=["straight", "obstacle", "rrt"])
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--out", type=Path, default=None, help="default: results_<variant> beside this file")
    args = parser.parse_args()
    set_threads(1)
    out = args.out or HERE / f"results_{args.variant}"
    plan = prepare(CHECKPOINT, LAYOUTS, args.episodes, 1, out_dir=out, videos=0, policy_type="rrt")
    q_actor = plan.policies["rrt"][0]
    settings = RRTStarSettings(boxes="obstacle") if args.variant == "obstacle" else RRTStarSettings()
    policy = make_rrt_policy(q_actor, settings, seed=0, straight=args.variant == "straight")
    plan.policies = {"rrt" if args.variant == "rrt" else f"rrt_{args.variant}": policy}
    tic = time.perf_counter()
    plan.run(progress=False)
    low = policy[-1]
    print(
        f"{args.variant}: {time.perf_counter() - tic:.0f} s; steps {low.calls}, planned {low.planned}, "
        f"reached {low.reached}, failed {low.failed}, planning {low.plan_seconds:.1f} s"
    )
    print(plan.written())


if __name__ == "__main__":
    main()

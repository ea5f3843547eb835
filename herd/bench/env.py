"""Env throughput: random spatial actions through the bare world, the TorchRL env or a ParallelEnv.

    python -m herd.bench.env --layout small_columns --steps 300 --seed 0 --json --impl world --impl env

Every (layout, impl) pair prints one line (JSON with --json). The world and env impls see the same
seeded layouts and actions, so `env_overhead` (env seconds / world seconds - 1, printed when both ran)
is the cost of the TorchRL wrapper alone. Construction, JIT warm-up and the first reset are not timed.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence

import numpy as np

from herd.world import BoxDeliveryWorld
from herd.world.config import NUM_ACTIONS

IMPLS = ("world", "env", "parallel")


def bench_world(layout: str, steps: int, seed: int, physics: dict) -> dict:
    """N random actions through world.step, resetting when an episode ends."""
    from herd.envs import resolve_env_config

    cfg, _, _ = resolve_env_config(layout, **_overrides(physics))
    world = BoxDeliveryWorld(cfg)
    world.reset(seed)
    actions = np.random.default_rng(seed).integers(0, NUM_ACTIONS, size=steps)
    ended = physics_steps = contact_steps = 0
    start = time.perf_counter()
    for a in actions:
        res = world.step(action=int(a))
        physics_steps += res.physics_steps
        contact_steps += res.contact_steps
        if res.terminated or res.truncated:
            ended += 1
            world.reset()
    rec = _record(layout, "world", 1, steps, time.perf_counter() - start, ended, cfg.physics)
    # where the time goes: physics steps per decision step, and those that ran pymunk (contact possible)
    rec["physics_steps_per_step"] = round(physics_steps / steps, 1)
    rec["pymunk_steps_per_step"] = round(contact_steps / steps, 1)
    return rec


def bench_env(layout: str, steps: int, seed: int, physics: dict) -> dict:
    """The same N actions through BoxDeliveryEnv.step_and_maybe_reset (what a collector calls)."""
    import torch

    from herd.envs import make_env

    env = make_env(layout, seed=seed, **_overrides(physics))
    td = env.reset()
    actions = torch.from_numpy(np.random.default_rng(seed).integers(0, NUM_ACTIONS, size=steps))
    ended = 0
    start = time.perf_counter()
    for a in actions:
        td["action"] = a
        out, td = env.step_and_maybe_reset(td)
        ended += int(out["next", "done"])
    return _record(layout, "env", 1, steps, time.perf_counter() - start, ended, env.world.config.physics)


def bench_parallel(layout: str, steps: int, seed: int, physics: dict, workers: int, start_method: str) -> dict:
    """ParallelEnv of K workers; `steps` counts env steps over all workers (steps // K batched steps)."""
    import torch

    from herd.envs import make_parallel_env, resolve_env_config

    env = make_parallel_env(workers, layout, seed=seed, mp_start_method=start_method, **_overrides(physics))
    try:
        td = env.reset()
        rounds = max(1, steps // workers)
        actions = torch.from_numpy(np.random.default_rng(seed).integers(0, NUM_ACTIONS, size=(rounds, workers)))
        ended = 0
        start = time.perf_counter()
        for a in actions:
            td["action"] = a
            out, td = env.step_and_maybe_reset(td)
            ended += int(out["next", "done"].sum())
        seconds = time.perf_counter() - start
    finally:
        env.close()
    cfg = resolve_env_config(layout, **_overrides(physics))[0].physics
    return _record(layout, "parallel", workers, rounds * workers, seconds, ended, cfg)


def _overrides(physics: dict) -> dict:
    return {"physics": physics} if physics else {}


def _record(layout: str, impl: str, workers: int, steps: int, seconds: float, ended: int, cfg) -> dict:
    return {
        "layout": layout,
        "impl": impl,
        "workers": workers,
        "steps": steps,
        "seconds": round(seconds, 4),
        "steps_per_s": round(steps / seconds, 2) if seconds > 0 else None,
        "episodes_ended": ended,
        "physics_dt": cfg.dt,
        "skip_free_motion": cfg.skip_free_motion,
    }


def _warm_up(physics: dict) -> None:
    """Load the compiled (numba) code once so that no impl pays for it inside its timing."""
    from herd.envs import resolve_env_config

    world = BoxDeliveryWorld(resolve_env_config("small_columns", **_overrides(physics))[0])
    world.reset(0)
    for a in (0, 4700, 9215):
        world.step(action=a)


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    from herd.envs import LAYOUTS

    p = argparse.ArgumentParser(prog="python -m herd.bench.env", description=__doc__.split("\n")[0])
    p.add_argument("--layout", action="append", help=f"repeatable, or 'all' ({', '.join(LAYOUTS)})")
    p.add_argument("--steps", type=int, default=300, help="env steps per measurement")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--impl", action="append", choices=IMPLS, help="repeatable; default: world and env")
    p.add_argument("--workers", type=int, default=2, help="ParallelEnv workers (impl parallel)")
    p.add_argument("--physics-dt", type=float, default=None, help="WorldConfig.physics.dt in seconds")
    p.add_argument("--no-skip", action="store_true", help="physics.skip_free_motion=false: pymunk every step")
    p.add_argument("--mp-start-method", default="fork", choices=("fork", "spawn", "forkserver"))
    p.add_argument("--json", action="store_true", help="one JSON object per line")
    args = p.parse_args(argv)
    layouts = args.layout or ["small_empty"]
    args.layout = list(LAYOUTS) if "all" in layouts else layouts
    unknown = sorted(set(args.layout) - set(LAYOUTS))
    if unknown:
        p.error(f"unknown layout(s) {unknown}; known: {', '.join(LAYOUTS)} or 'all'")
    if args.steps < 1:
        p.error(f"--steps must be a positive integer, got {args.steps}")
    if args.workers < 1:
        p.error(f"--workers must be a positive integer, got {args.workers}")
    if args.physics_dt is not None and not args.physics_dt > 0:
        p.error(f"--physics-dt must be a positive number of seconds, got {args.physics_dt}")
    args.impl = args.impl or ["world", "env"]
    args.physics = {} if args.physics_dt is None else {"dt": args.physics_dt}
    if args.no_skip:
        args.physics["skip_free_motion"] = False
    return args


def main(argv: Sequence[str] | None = None) -> list[dict]:
    args = parse_args(argv)
    _warm_up(args.physics)
    records = []
    for layout in args.layout:
        by_impl = {}
        for impl in args.impl:
            if impl == "world":
                rec = bench_world(layout, args.steps, args.seed, args.physics)
            elif impl == "env":
                rec = bench_env(layout, args.steps, args.seed, args.physics)
            else:
                rec = bench_parallel(layout, args.steps, args.seed, args.physics, args.workers, args.mp_start_method)
            by_impl[impl] = rec
        if "world" in by_impl and "env" in by_impl:
            ratio = by_impl["env"]["seconds"] / by_impl["world"]["seconds"]
            by_impl["env"]["env_overhead"] = round(ratio - 1, 4)
        for rec in by_impl.values():
            print(json.dumps(rec) if args.json else _human(rec), flush=True)
        records.extend(by_impl.values())
    return records


def _human(rec: dict) -> str:
    extra = f", env overhead {rec['env_overhead']:+.1%}" if "env_overhead" in rec else ""
    if "pymunk_steps_per_step" in rec:
        extra += f", {rec['pymunk_steps_per_step']} of {rec['physics_steps_per_step']} physics steps in pymunk"
    return (
        f"{rec['layout']:14s} {rec['impl']:8s} x{rec['workers']}: {rec['steps']} steps in "
        f"{rec['seconds']:.2f} s = {rec['steps_per_s']:.1f} steps/s, {rec['episodes_ended']} episodes ended, "
        f"dt {rec['physics_dt']}{'' if rec['skip_free_motion'] else ', no skip'}{extra}"
    )


if __name__ == "__main__":
    main(sys.argv[1:])

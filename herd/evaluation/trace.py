"""The first steps of a checkpoint's first test episode, step by step: what a shipped checkpoint is held to.

A whole HeRD episode replays exactly only on CPUs whose float kernels match the recording's (an AVX-512
machine and one without it sample diffusion paths that differ in the sixth digit, and over a hundred
steps of contact physics that grows into another episode). The first few steps do not diverge, so a
trace of them, compared with a tolerance, catches a renamed parameter, a changed default or a changed
sampler on any machine.

    python -m herd.evaluation.trace CHECKPOINT --steps 6 --out trace.json   # record a reference
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from herd.envs import make_env
from herd.policies.binding import bind_env, required_low_level
from herd.policies.hierarchical import ROUTE_KEY
from herd.policies.registry import load_policy


def trace_first_steps(checkpoint: str | Path, steps: int, layout: str | None = None, seed: int = 1) -> list[dict]:
    """Per step of test episode 0 (herd.evaluation.episodes' protocol): action, route, waypoints, robot pose."""
    loaded = load_policy(checkpoint)
    layout = layout or loaded.config["env"]["layout"]
    low_level = required_low_level(loaded.module)
    env = make_env(loaded.config["env"], layout=layout, **({"low_level": low_level} if low_level else {}))
    bind_env(loaded.module, env)
    env.set_seed(seed)
    env.reset()  # the protocol skips the stream's first reset
    td = env.reset()
    td["is_init"] = torch.ones(1, dtype=torch.bool)
    rows: list[dict[str, Any]] = []
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        for _ in range(steps):
            td = loaded.module(td)
            row: dict[str, Any] = {"action": int(td["action"].reshape(-1)[0])}
            if ROUTE_KEY in td:
                row["shortest_path_pushes"] = bool(td[ROUTE_KEY].reshape(-1)[0])
            if "waypoints" in td and bool(td["waypoints_valid"].reshape(-1).any()):
                row["waypoints"] = td["waypoints"].reshape(-1, 2).tolist()
            td = env.step(td)
            row["robot_pose"] = np.asarray(env.world.robot_pose, dtype=float).tolist()
            row["boxes"] = int(td["next", "boxes_total"])
            rows.append(row)
            if bool(td["next", "done"]):
                break
            td = td["next"].clone()
    env.close()
    return rows


def trace_mismatches(replayed: list[dict], recorded: list[dict], atol: float = 1e-3) -> list[str]:
    """What differs between two traces, one line per difference (empty: they agree within `atol`)."""
    if len(replayed) != len(recorded):
        return [f"{len(replayed)} steps replayed, {len(recorded)} recorded"]
    found = []
    for i, (got, want) in enumerate(zip(replayed, recorded, strict=True)):
        for key in ("action", "shortest_path_pushes", "boxes"):
            if got.get(key) != want.get(key):
                found.append(f"step {i}: {key} {got.get(key)} != {want.get(key)}")
        for key in ("robot_pose", "waypoints"):
            if (key in got) != (key in want):
                found.append(f"step {i}: {key} {'only replayed' if key in got else 'only recorded'}")
            elif key in want and np.shape(got[key]) != np.shape(want[key]):
                found.append(f"step {i}: {key} shape {np.shape(got[key])} != {np.shape(want[key])}")
            elif key in want and not np.allclose(got[key], want[key], atol=atol):
                found.append(f"step {i}: {key} differs by more than {atol}")
    return found


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("--steps", type=int, default=6)
    parser.add_argument("--layout", default=None)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    if args.out.exists():
        raise SystemExit(f"{args.out} exists; remove it to record a new trace")
    rows = trace_first_steps(args.checkpoint, args.steps, args.layout, args.seed)
    args.out.write_text(json.dumps(rows, indent=1) + "\n")
    print(f"{len(rows)} steps -> {args.out}")


if __name__ == "__main__":
    main()

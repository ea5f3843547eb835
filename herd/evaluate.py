"""Evaluate a trained checkpoint (and baselines) on fixed seeds; write episodes.csv, summary.json, a table.

    python -m herd.evaluate runs/sam/+experiment=sam,env=small_empty --episodes 20 --baseline random

The policy is rebuilt from the config stored in the checkpoint; every policy compared sees the same
layouts (one seeded stream per layout, reference protocol).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import torch
from omegaconf import OmegaConf

from herd.evaluation.episodes import random_policy, run_episodes, table, write_results
from herd.models import make_qnet
from herd.models.dqn import make_qvalue_actor
from herd.training.checkpoint import load_checkpoint, resolve_checkpoint


def checkpoint_policy(folder: Path) -> tuple[torch.nn.Module, dict]:
    """(greedy Q actor, stored config) from a checkpoint folder."""
    state, config = load_checkpoint(folder)
    net = make_qnet(config["qnet"]["name"], **(config["qnet"].get("kwargs") or {}))
    net.load_state_dict(state["qnet"])
    net.eval()
    return make_qvalue_actor(net), config


def evaluate(
    checkpoint: str | Path | None,
    layouts: list[str] | None = None,
    episodes: int | None = None,
    seed: int | None = None,
    baselines: tuple[str, ...] = (),
    out_dir: Path | None = None,
    videos: int | None = None,
    config: dict | None = None,
) -> dict[str, Any]:
    """Run the checkpoint's greedy policy and the named baselines; returns the summary."""
    policies = {}
    if checkpoint is not None:
        folder = resolve_checkpoint(checkpoint)
        actor, config = checkpoint_policy(folder)
        policies["dqn"] = actor
        out_dir = out_dir or folder.parent.parent / ("eval_best" if folder.name == "best" else "eval")
    if config is None:
        raise ValueError("evaluate needs a checkpoint or a config")
    ev = config.get("eval", {})
    layouts = layouts or list(ev.get("layouts", [config["env"]["layout"]]))
    episodes = episodes or int(ev.get("episodes", 20))
    seed = int(ev.get("seed", 1)) if seed is None else seed
    videos = int(ev.get("videos", 0)) if videos is None else videos
    out_dir = Path(out_dir or "outputs/eval")
    for name in baselines:
        if name != "random":
            raise ValueError(f"unknown baseline {name!r}; available: random")
        policies["random"] = random_policy(seed)
    env_cfg = OmegaConf.create(config)
    rows = []
    for name, policy in policies.items():
        for layout in layouts:
            rows += run_episodes(policy, env_cfg, layout, episodes, seed, out_dir / "videos", videos, name)
    return write_results(rows, out_dir)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("checkpoint", help="a run folder, its checkpoints/ folder, a step_* or the best folder")
    parser.add_argument("--layout", action="append", help="repeatable; default: the run's eval.layouts")
    parser.add_argument("--episodes", type=int, help="per layout (default: the run's eval.episodes, 20)")
    parser.add_argument("--seed", type=int, help="evaluation stream seed (default: the run's eval.seed, 1)")
    parser.add_argument("--baseline", action="append", default=[], help="also evaluate: random")
    parser.add_argument("--videos", type=int, help="episodes per layout and policy written as GIF")
    parser.add_argument("--out", type=Path, help="output folder (default: <run>/eval, <run>/eval_best for best)")
    args = parser.parse_args(argv)
    if args.episodes is not None and args.episodes < 1:
        parser.error(f"--episodes must be positive, got {args.episodes}")
    summary = evaluate(
        args.checkpoint, args.layout, args.episodes, args.seed, tuple(args.baseline), args.out, args.videos
    )
    print(table(summary))


if __name__ == "__main__":
    main()

"""Wall-clock of one evaluation played serially and in worker processes, side by side in one run.

    python -m herd.bench.eval --layouts small_empty small_columns --episodes 4

Evaluates a checkpoint (default: the shipped HeRD one) twice with the same seeds: in this process on one
torch thread (`workers=1`, the serial path) and in `--workers` processes (herd.evaluation.parallel), and
reports both wall-clocks, their ratio and whether the per-episode rows (episodes.csv) are identical. The
parallel time includes starting the workers. Each into a temporary folder; nothing is written elsewhere.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Any

import torch

from herd.bench.cli import print_record
from herd.envs import LAYOUTS
from herd.evaluation.parallel import AUTO, resolve_workers
from herd.evaluation.plan import prepare
from herd.evaluation.shipped import HERD, REPO

KEYS = ("checkpoint", "layouts", "episodes", "workers", "serial_s", "parallel_s", "parallel_over_serial", "rows_match")


def bench(
    checkpoint: Path,
    layouts: list[str],
    episodes: int,
    workers: int | str = AUTO,
    seed: int = 1,
    max_steps: int | None = None,
) -> dict[str, Any]:
    """Both evaluations of `checkpoint`; their wall-clocks (s), parallel over serial and whether the rows match."""
    torch.set_num_threads(1)  # the serial run's rows are the workers' on one thread (herd.evaluation.parallel)
    count = resolve_workers(workers, len(layouts) * episodes)
    seconds, rows = {}, {}
    with tempfile.TemporaryDirectory(prefix="herd-bench-eval-") as tmp:
        for name, n in (("serial", 1), ("parallel", count)):
            plan = prepare(checkpoint, layouts, episodes, seed, out_dir=Path(tmp) / name, videos=0, workers=n)
            if max_steps is not None:
                plan.max_steps = max_steps
            tic = time.perf_counter()
            plan.run(progress=False)
            seconds[name] = time.perf_counter() - tic
            rows[name] = (Path(tmp) / name / "episodes.csv").read_text()
    return {
        "checkpoint": _shown(checkpoint),
        "layouts": ",".join(layouts),
        "episodes": episodes,
        "workers": count,
        "serial_s": seconds["serial"],
        "parallel_s": seconds["parallel"],
        "parallel_over_serial": seconds["parallel"] / seconds["serial"],
        "rows_match": rows["parallel"] == rows["serial"],
    }


def _shown(path: Path) -> str:
    """The checkpoint relative to the repository where it is inside it (records carry no machine's paths)."""
    try:
        return str(path.resolve().relative_to(REPO))
    except ValueError:
        return str(path)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(
        prog="python -m herd.bench.eval", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("checkpoint", nargs="?", type=Path, default=REPO / HERD.source, help="default: shipped HeRD")
    p.add_argument("--layouts", nargs="+", choices=LAYOUTS, default=["small_empty", "small_columns"])
    p.add_argument("--episodes", type=int, default=4, help="per layout (the protocol's 20 takes far longer)")
    p.add_argument("--workers", default=AUTO, help="processes of the parallel run (auto: one per core)")
    p.add_argument("--seed", type=int, default=1, help="evaluation stream seed")
    p.add_argument("--max-steps", type=int, help="cut each episode after this many steps (default: none)")
    p.add_argument("--json", action="store_true", help="one JSON line with the machine")
    args = p.parse_args(argv)
    if args.episodes < 1:
        p.error(f"--episodes must be positive, got {args.episodes}")
    if args.max_steps is not None and args.max_steps < 1:
        p.error(f"--max-steps must be positive, got {args.max_steps}")
    try:
        resolve_workers(args.workers, 1)
    except ValueError as err:
        p.error(f"--{err}")
    record = bench(args.checkpoint, args.layouts, args.episodes, args.workers, args.seed, args.max_steps)
    print_record(record, args.json, KEYS)


if __name__ == "__main__":
    main()

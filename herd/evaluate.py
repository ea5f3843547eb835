"""Evaluate a trained checkpoint (and baselines) on fixed seeds; write episodes.csv, summary.json, a table.

    python -m herd.evaluate runs/sam/env-small_empty__experiment-sam --episodes 20 --baseline random

The policy is rebuilt by the policy registry from the config stored in the checkpoint (its `policy.type`);
a component trained elsewhere comes from `--component NAME=FOLDER`. Every policy compared sees the same
layouts (one seeded stream per layout, reference protocol). Results go to one folder per checkpoint,
`<run>/eval/step_XXXXXXXX/` (`<run>/eval/best_step_XXXXXXXX/` for `best`), or `--out`. Results already
there are never replaced unless `--overwrite` is given: the default folder is then kept and the results
go to a new one beside it (`step_XXXXXXXX-2`, said before the episodes), so evaluating a shipped
checkpoint leaves its committed results as they are; an `--out` that holds results is refused. An
evaluation that fails or is stopped part-way leaves the episodes it played in `episodes.partial.csv`.
The episodes play in `--workers` processes (default: the run's eval.workers, auto: one per core), one
torch thread each, with the rows a serial run on one torch thread gives (`--workers 1`: in this process).
"""

# The command line only (the docstring above is its --help); the evaluation is herd.evaluation.plan.

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import yaml

from herd.envs import LAYOUTS
from herd.evaluation.episodes import table
from herd.evaluation.parallel import resolve_workers
from herd.evaluation.plan import BASELINES, default_out_dir, evaluate, prepare
from herd.io.checkpoint import CheckpointError
from herd.io.threads import add_threads_option, set_threads
from herd.policies.registry import POLICY_TYPES

# what callers import from herd.evaluate besides main (defined in herd.evaluation.plan, re-exported)
__all__ = ["BASELINES", "default_out_dir", "evaluate", "main", "prepare"]

PROG = "python -m herd.evaluate"


def parse_components(items: list[str]) -> dict[str, str]:
    """`NAME=FOLDER` strings as {component: folder}; one ValueError for a malformed one."""
    out: dict[str, str] = {}
    for item in items:
        name, sep, folder = item.partition("=")
        if not sep or not name.strip() or not folder.strip():
            raise ValueError(f"--component expects NAME=FOLDER (e.g. diffusion=runs/diffusion/...), got {item!r}")
        out[name.strip()] = folder.strip()
    return out


def parse_overrides(items: list[str]) -> dict[str, Any]:
    """`KEY=VALUE` strings (dotted keys, YAML values) as a dict; one ValueError for a malformed one."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--set expects KEY=VALUE (e.g. env.controller.stop_rule=main), got {item!r}")
        out[key.strip()] = yaml.safe_load(value)
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("checkpoint", help="a run folder, its checkpoints/ folder, a step_* or the best folder")
    parser.add_argument("--layout", action="append", choices=LAYOUTS, help="repeatable; default: eval.layouts")
    parser.add_argument("--episodes", type=int, help="per layout (default: the run's eval.episodes, 20)")
    parser.add_argument("--seed", type=int, help="evaluation stream seed (default: the run's eval.seed, 1)")
    parser.add_argument("--baseline", action="append", default=[], choices=BASELINES, help="also evaluate these")
    parser.add_argument("--videos", type=int, help="episodes per layout and policy written as GIF")
    parser.add_argument(
        "--out", type=Path, help="output folder (default: <run>/eval/<step folder name>, or a new one beside it)"
    )
    parser.add_argument("--overwrite", action="store_true", help="replace results already in the output folder")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="replace a key of the checkpoint's config, e.g. env.controller.stop_rule=main (repeatable)",
    )
    parser.add_argument(
        "--component",
        action="append",
        default=[],
        metavar="NAME=FOLDER",
        help="a part of the checkpoint's policy trained elsewhere, e.g. diffusion=runs/diffusion/... (repeatable)",
    )
    parser.add_argument(
        "--policy-type",
        choices=sorted(POLICY_TYPES),
        help="build this registered policy type instead of the checkpoint's policy.type (e.g. q_diffusion)",
    )
    parser.add_argument(
        "--workers",
        help="processes playing the episodes: a count or auto (one per core, at most one per episode; "
        "default: the run's eval.workers, auto); 1 plays them here",
    )
    add_threads_option(parser)
    args = parser.parse_args(argv)
    if args.workers is not None:
        try:
            resolve_workers(args.workers, 1)
        except ValueError as err:
            parser.error(f"--{err}")
    set_threads(args.threads, "--threads")
    if args.episodes is not None and args.episodes < 1:
        parser.error(f"--episodes must be positive, got {args.episodes}")
    if args.videos is not None and args.videos < 0:
        parser.error(f"--videos must be >= 0, got {args.videos}")
    try:
        overrides = parse_overrides(args.set)
        components = parse_components(args.component)
        plan = prepare(
            args.checkpoint,
            args.layout,
            args.episodes,
            args.seed,
            tuple(args.baseline),
            args.out,
            args.videos,
            overwrite=args.overwrite,
            overrides=overrides,
            components=components,
            policy_type=args.policy_type,
            fresh=True,  # without --out: results already in the default folder are kept, a new one is used
            workers=args.workers,
        )
    except (CheckpointError, ValueError, FileExistsError) as err:
        parser.exit(1, f"{PROG}: error: {' '.join(str(err).split())}\n")
    if plan.note:
        print(f"note: {plan.note}", flush=True)
    print(table(plan.run()))
    print(plan.written())


if __name__ == "__main__":
    main()

"""`python -m herd.tables RUN_DIR ... --out DIR`: the paper's Tables I and II and the training curves.

The command line; the evaluation, pooling and table logic is herd.evaluation.paper_tables (its
docstring says what is evaluated where).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from herd.evaluation.paper_tables import ENVIRONMENTS, EXPERIMENTS, PROG, TablesError, make_tables
from herd.evaluation.paper_tables import __doc__ as TABLES_DOC
from herd.io.threads import add_threads_option, set_threads


def _names(text: str, allowed: Sequence[str], option: str, parser: argparse.ArgumentParser) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    bad = [n for n in names if n not in allowed]
    if bad:
        parser.error(f"{option}: unknown {', '.join(bad)}; choose from {', '.join(allowed)}")
    return names


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog=PROG, description=TABLES_DOC, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("runs", nargs="+", metavar="RUN_DIR", help="run folders (or checkpoint folders)")
    parser.add_argument("--out", type=Path, required=True, help="folder for the tables, runs.json and curves.png")
    parser.add_argument("--episodes", type=int, default=20, help="per environment and run (default: 20)")
    parser.add_argument("--seed", type=int, default=1, help="evaluation stream seed (default: 1)")
    parser.add_argument("--checkpoint", choices=("best", "last"), default="best", help="default: best, else last")
    parser.add_argument("--videos", type=int, default=0, help="episodes per environment written as GIF")
    parser.add_argument("--overwrite", action="store_true", help="evaluate again, replacing results already held")
    parser.add_argument(
        "--layouts",
        default=",".join(ENVIRONMENTS),
        help="comma-separated subset of the paper's environments to evaluate on (default: all four)",
    )
    parser.add_argument(
        "--curves",
        default="herd,no_diffusion",
        help="comma-separated experiments drawn in curves.png (default: herd,no_diffusion; '' for none)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no tqdm bar")
    add_threads_option(parser)
    args = parser.parse_args(argv)
    set_threads(args.threads)
    if args.episodes < 1:
        parser.error(f"--episodes must be positive, got {args.episodes}")
    if args.videos < 0:
        parser.error(f"--videos must be >= 0, got {args.videos}")
    layouts = _names(args.layouts, ENVIRONMENTS, "--layouts", parser)
    if not layouts:
        parser.error("--layouts names no environment")
    curves = _names(args.curves, EXPERIMENTS, "--curves", parser)
    if args.out.exists() and not args.out.is_dir():
        parser.error(f"--out {args.out} exists and is not a folder")
    try:
        make_tables(
            args.runs,
            args.out,
            args.episodes,
            args.seed,
            args.checkpoint,
            args.videos,
            args.overwrite,
            layouts,
            curves,
            progress=not args.no_progress,
        )
    except TablesError as err:  # one line, as herd.evaluate reports a bad checkpoint
        parser.exit(1, f"{PROG}: error: {' '.join(str(err).split())}\n")


if __name__ == "__main__":
    main()

"""`python -m herd.tables RUN_DIR ... --out DIR`: the paper's Tables I and II and the training curves.

The command line; the evaluation, pooling and table logic is herd.evaluation.paper_tables (its
docstring says what is evaluated where). Folders given that hold no checkpoint (a run that failed to
start, or one not yet at its first checkpoint: `runs/herd/*` matches them too) are skipped and named on stderr.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from herd.evaluation.iqm_table import write_iqm
from herd.evaluation.paper_tables import ENVIRONMENTS, EXPERIMENTS, PROG, TablesError, make_tables
from herd.evaluation.paper_tables import __doc__ as TABLES_DOC
from herd.io.threads import add_threads_option, set_threads


def _names(text: str, allowed: Sequence[str], option: str, parser: argparse.ArgumentParser) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    bad = [n for n in names if n not in allowed]
    if bad:
        parser.error(f"{option}: unknown {', '.join(bad)}; choose from {', '.join(allowed)}")
    return names


def holds_checkpoint(path: Path) -> bool:
    """Whether a folder is a checkpoint or holds one (a run folder or its checkpoints/); False for a run
    stopped before its first checkpoint (one that failed to start, or is starting now)."""
    if (path / "state.pt").is_file():
        return True
    root = path if path.name == "checkpoints" else path / "checkpoints"
    return any(root.glob("step_*")) or any(root.glob(".old_step_*")) or (root / "best").is_dir()


def without_empty_runs(paths: Sequence[str]) -> tuple[list[str], list[str]]:
    """(paths kept, folders skipped): `runs/herd/*` also matches run folders that hold no checkpoint yet (Hydra's
    `.hydra/` is there); any other path is kept, for the tables to report as no run folder."""
    kept, skipped = [], []
    for path in paths:
        folder = Path(path)
        run_started = (folder / ".hydra").is_dir() or (folder / "train.log").is_file()
        (skipped if run_started and not holds_checkpoint(folder) else kept).append(path)
    return kept, skipped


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
    parser.add_argument(
        "--task-metrics",
        action="store_true",
        help="add Bench-Push's success rate, efficiency and effort columns (default: the paper's columns)",
    )
    parser.add_argument(
        "--iqm",
        action="store_true",
        help="also iqm.md / iqm.csv: each method's interquartile mean over training runs and environments "
        "with a 95%% stratified-bootstrap interval (rliable's few-seed estimate)",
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
    runs, skipped = without_empty_runs(args.runs)
    for folder in skipped:
        print(f"{PROG}: skipping {folder}: no checkpoint in it (a run stopped before its first one)", file=sys.stderr)
    if not runs:
        parser.exit(1, f"{PROG}: error: none of the {len(skipped)} folder(s) given holds a checkpoint\n")
    try:
        pooled = make_tables(
            runs,
            args.out,
            args.episodes,
            args.seed,
            args.checkpoint,
            args.videos,
            args.overwrite,
            layouts,
            curves,
            progress=not args.no_progress,
            task_metrics=args.task_metrics,
        )
    except TablesError as err:  # one line, as herd.evaluate reports a bad checkpoint
        parser.exit(1, f"{PROG}: error: {' '.join(str(err).split())}\n")
    if args.iqm:
        print("\n" + write_iqm(pooled, args.out, args.episodes))
        print(f"written to {args.out}: iqm.md, iqm.csv")


if __name__ == "__main__":
    main()

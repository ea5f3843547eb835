"""The README's results table, written from the committed evaluations of the lite-60k runs.

    python -m herd.evaluation.readme_table            # rewrite the block between the markers in README.md
    python -m herd.evaluation.readme_table --check    # exit 1 if README.md's block is not what it would write

Why: the README's first table must not drift from the evaluations it summarises, so it is printed from
them (each run's `eval/best_step_*` episodes on eval seeds 1 and 2, as herd.tables wrote them) and a
test compares it with README.md. It reuses herd.tables' pooling and the paper's figures; it plays no
episode (herd.tables checked each evaluation's eval seed when it wrote them).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from herd.evaluation.paper_tables import (
    ENV_TITLES,
    ENVIRONMENTS,
    LABELS,
    PAPER,
    PER_LAYOUT,
    TABLE1,
    TABLE2,
    RunPlan,
    TablesError,
    layouts_for,
    locate,
    pool,
    read_rows,
)

REPO_ROOT = Path(__file__).resolve().parents[2]
RUNS = Path("experiments/tables_60k/runs")  # relative to the repository root, as the README names it
EVAL_SEEDS = (1, 2)  # the reference's evaluation seed, and a second, different one
EPISODES = 20  # per room, eval seed and training seed
BEGIN = "<!-- results table: written by `python -m herd.evaluation.readme_table`; do not edit by hand -->"
END = "<!-- end of results table -->"


def held_plans(run_dirs: Sequence[Path], seeds: Sequence[int] = EVAL_SEEDS, episodes: int = EPISODES) -> list[RunPlan]:
    """One plan per run with the committed episodes of every eval seed in `seeds`; TablesError if any is missing."""
    from herd.evaluation.plan import default_out_dir

    plans = []
    for path in run_dirs:
        run_dir, folder, _ = locate(path)
        config = json.loads((folder / "config.json").read_text())
        plan = RunPlan(run_dir, folder, config, layouts_for(config), default_out_dir(folder, seeds[0]))
        for seed in seeds:
            out_dir = default_out_dir(folder, seed)
            if not (out_dir / "episodes.csv").is_file():
                raise TablesError(f"{out_dir}: no committed evaluation on eval seed {seed} (herd.tables --seed {seed})")
            rows = [r for r in read_rows(out_dir, config) if r["layout"] in plan.layouts]
            for layout in plan.layouts:
                count = sum(r["layout"] == layout for r in rows)
                if count != episodes:
                    raise TablesError(f"{out_dir} holds {count} {layout} episodes, not {episodes}")
            plan.rows += rows
        plans.append(plan)
    return plans


def _cell(stats: dict, paper: tuple[float, float, float, float]) -> str:
    return f"{stats['boxes_mean']:.2f} / {stats['distance_mean']:.0f} ({paper[0]:.2f} / {paper[2]:.0f})"


def render(pooled: dict, seeds: Sequence[int] = EVAL_SEEDS, episodes: int = EPISODES) -> str:
    """The block: one row per method (Table I's, then Table II's ablations), a column per room."""
    header = "| method | paper's table | " + " | ".join(ENV_TITLES[e] for e in ENVIRONMENTS) + " | training seeds |"
    lines = [header, "|---" * (len(ENVIRONMENTS) + 3) + "|"]
    for table, experiments in (("I", TABLE1), ("II", TABLE2[1:])):
        for experiment in experiments:
            cells = pooled.get(experiment, {})
            if not cells:
                continue
            row = [_cell(cells[e], PAPER[experiment][e]) if e in cells else "-" for e in ENVIRONMENTS]
            counts = sorted({s["seeds"] for s in cells.values()})
            per_room = " per room" if experiment in PER_LAYOUT else ""
            seeds_text = " or ".join(map(str, counts)) + per_room
            lines.append(f"| {LABELS[experiment]} | {table} | " + " | ".join(row) + f" | {seeds_text} |")
    herd = pooled.get("herd", {})
    eval_seeds = " and ".join(map(str, seeds))
    lines += [
        "",
        f"Each cell: boxes delivered / distance driven in metres, ours (the paper's). Ours: the mean over "
        f"{episodes} episodes per room on each of eval seeds {eval_seeds} for each training seed's best "
        "checkpoint. Lite networks (smaller than the paper's), trained on the paper's schedule: 1,000 warm-up "
        "steps, then up to 60,000 (some runs stopped earlier). SAM trains in each room, every other row in the "
        "large rooms only. Distance is the paper's chord sum.",
    ]
    if all(e in herd for e in ENVIRONMENTS):
        gaps = [abs(herd[e]["boxes_mean"] - PAPER["herd"][e][0]) for e in ENVIRONMENTS]
        ratios = [herd[e]["distance_mean"] / PAPER["herd"][e][2] for e in ENVIRONMENTS]
        lines.append(
            f"HeRD's boxes are within {max(gaps):.2f} of the paper's in every room; it drives "
            f"{min(ratios):.2f} to {max(ratios):.2f} times the paper's distance."
        )
    return "\n".join(lines) + "\n"


def table_text(root: Path = REPO_ROOT) -> str:
    """The block for the runs committed under `root` (paths in it relative to `root`)."""
    runs = sorted(p for p in (root / RUNS).iterdir() if p.is_dir())
    if not runs:
        raise TablesError(f"no runs under {root / RUNS}")
    return render(pool(held_plans(runs)))


def replace_block(readme: str, block: str) -> str:
    """README text with the part between BEGIN and END replaced; ValueError naming a missing marker."""
    for marker in (BEGIN, END):
        if readme.count(marker) != 1:
            raise ValueError(f"README must hold the line {marker!r} exactly once")
    head, rest = readme.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return f"{head}{BEGIN}\n{block}{END}{tail}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m herd.evaluation.readme_table",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--readme", type=Path, default=REPO_ROOT / "README.md", help="default: the repository's")
    parser.add_argument("--check", action="store_true", help="only compare; exit 1 if the block differs")
    args = parser.parse_args(argv)
    try:
        old = args.readme.read_text()
        new = replace_block(old, table_text(args.readme.resolve().parent))
    except (OSError, ValueError) as err:  # TablesError is a ValueError
        parser.exit(1, f"{parser.prog}: error: {' '.join(str(err).split())}\n")
    if args.check:
        if new != old:
            print(f"{args.readme}: the results table differs from the evaluations; run {parser.prog}", file=sys.stderr)
            return 1
        return 0
    if new != old:
        args.readme.write_text(new)
    print(f"{args.readme}: results table {'rewritten' if new != old else 'already up to date'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

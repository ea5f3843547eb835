"""Issue 20's factor runs side by side: one row per factor, mean +- standard error over training seeds.

    python experiments/herd_learning/summarize.py [--at 10000] > experiments/herd_learning/factors.md

Reads runs.json (factor label -> run folders, each with logs/<name>/scalars as herd.train writes them) and
prints, per factor: the periodic evaluation's boxes (mean over the paper's four rooms, 5 episodes each on
stream seed 1000) at about 5k and 10k learning steps, its distance, the training episodes' boxes (mean of
the last 20 episodes) and, where logged, the per-episode diagnostics as fractions of the steps: stalls
(chord distance < 5 cm) and goals inside the 0.6 m arrival radius, and the mean reward terms.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]


def scalar(run: Path, key: str) -> list[tuple[int, float]]:
    """(step, value) rows of one logged scalar; [] when the run did not log it."""
    files = list(run.glob(f"logs/*/scalars/{key}.csv"))
    if not files:
        return []
    with files[0].open() as f:
        return [(int(float(r[0])), float(r[1])) for r in csv.reader(f) if r]


def first_at_or_after(rows: list[tuple[int, float]], step: int) -> float:
    """The value logged first at or after `step` (periodic evaluations land at an episode end after it)."""
    for s, v in rows:
        if s >= step:
            return v
    return math.nan


def last_at_or_before(rows: list[tuple[int, float]], step: int) -> float:
    before = [v for s, v in rows if s <= step]
    return before[-1] if before else math.nan


def run_row(run: Path, at: int) -> dict[str, float]:
    """One run's numbers at `at` env steps (warm-up included in herd.train's step count)."""
    steps = last_at_or_before(scalar(run, "train/episode_steps"), at)
    row = {
        "val_boxes_5k": first_at_or_after(scalar(run, "val/boxes"), at // 2),
        "val_boxes": first_at_or_after(scalar(run, "val/boxes"), at),
        "val_distance": first_at_or_after(scalar(run, "val/distance"), at),
        "train_boxes": last_at_or_before(scalar(run, "train/episode_boxes"), at),
        "train_return": last_at_or_before(scalar(run, "train/episode_reward"), at),
    }
    for key in ("stall_steps", "near_goal_steps"):
        row[key] = last_at_or_before(scalar(run, f"train/episode_{key}"), at) / steps
    for term in ("progress", "step_distance", "collision", "non_movement", "delivery"):
        row[f"r_{term}"] = last_at_or_before(scalar(run, f"train/episode_reward_{term}"), at)
    return row


def mean_se(values: list[float]) -> tuple[float, float]:
    vals = [v for v in values if not math.isnan(v)]
    if not vals:
        return math.nan, math.nan
    m = sum(vals) / len(vals)
    if len(vals) < 2:
        return m, math.nan
    var = sum((v - m) ** 2 for v in vals) / (len(vals) - 1)
    return m, math.sqrt(var / len(vals))


def fmt(values: list[float], digits: int = 2) -> str:
    m, se = mean_se(values)
    if math.isnan(m):
        return "-"
    seeds = " / ".join(f"{v:.{digits}f}" for v in values)
    return f"{m:.{digits}f} ± {se:.{digits}f} ({seeds})" if not math.isnan(se) else f"{m:.{digits}f} ({seeds})"


COLUMNS = [
    ("val boxes @5k", "val_boxes_5k", 2),
    ("val boxes @10k", "val_boxes", 2),
    ("val distance @10k (m)", "val_distance", 0),
    ("train boxes", "train_boxes", 2),
    ("train return", "train_return", 1),
    ("stall share", "stall_steps", 3),
    ("near-goal share", "near_goal_steps", 3),
    ("progress", "r_progress", 2),
    ("step penalty", "r_step_distance", 2),
    ("collision", "r_collision", 2),
    ("non-movement", "r_non_movement", 2),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--at", type=int, default=10000, help="env steps, warm-up included (default 10000)")
    parser.add_argument("--runs", type=Path, default=HERE / "runs.json")
    args = parser.parse_args()
    groups = json.loads(args.runs.read_text())
    print("| factor | seeds | " + " | ".join(c[0] for c in COLUMNS) + " |")
    print("|---|---|" + "---|" * len(COLUMNS))
    for label, folders in groups.items():
        rows = [run_row(ROOT / f, args.at) for f in folders]
        cells = [fmt([r[key] for r in rows], d) for _, key, d in COLUMNS]
        print(f"| {label} | {len(rows)} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()

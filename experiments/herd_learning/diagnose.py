"""The trained lite-20k policies' greedy episodes in LargeColumns, term by term (issue 20, diagnostics).

    bash experiments/herd_learning/diagnose.sh      # evaluates each best checkpoint, 5 episodes, eval seed 1
    python experiments/herd_learning/diagnose.py > experiments/herd_learning/diagnostics.md

One row per policy (diagnostics/<run>_large_columns.csv, herd.evaluate's episodes.csv): boxes, steps,
the reference's chord distance and the odometry, their ratio, the share of steps that stall (chord under
5 cm) or aim inside the controller's 0.6 m arrival radius, and the episode's sum of each reward term.
"""

from __future__ import annotations

import csv
from pathlib import Path

HERE = Path(__file__).resolve().parent
TERMS = ("progress", "delivery", "step_distance", "collision", "non_movement")


def main() -> None:
    print(
        "| run | episodes | boxes | steps | distance (m) | odometry (m) | chord / odometry | stall share "
        "| near-goal share | " + " | ".join(TERMS) + " |"
    )
    print("|---|" + "---|" * (8 + len(TERMS)))
    for path in sorted((HERE / "diagnostics").glob("*_large_columns.csv")):
        rows = list(csv.DictReader(path.open()))

        def mean(key: str, rows: list[dict[str, str]] = rows) -> float:
            return sum(float(r[key]) for r in rows) / len(rows)

        steps = mean("steps")
        cells = [
            f"{mean('boxes'):.2f}",
            f"{steps:.0f}",
            f"{mean('distance'):.0f}",
            f"{mean('odometry'):.0f}",
            f"{mean('distance') / mean('odometry'):.2f}",
            f"{mean('stall_steps') / steps:.3f}",
            f"{mean('near_goal_steps') / steps:.3f}",
            *(f"{mean(f'reward_{t}'):.2f}" for t in TERMS),
        ]
        name = path.name.removesuffix("_large_columns.csv")
        print(f"| {name} | {len(rows)} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()

"""The lite-60k HeRD Q-networks (3 training seeds) under the strategic low level in place of their own.

    bash experiments/strategic_60k/cross_eval.sh   # evaluates, then: python experiments/strategic_60k/cross_eval.py

Each seed's best checkpoint is evaluated on eval seed 1 (20 episodes per room) with the low level swapped
for experiments/strategic_demos/checkpoint_best (`--component diffusion=...`), and compared with its own
evaluation on the same seeded rooms (experiments/tables_60k/runs/herd_seed*/eval/best_step_*/, eval seed 1).
The Q-network picks the goals in both; only the paths to them change. Per room: boxes and chord distance
with each low level, their difference per training seed, and the mean difference over the training seeds
± its standard error over them.
"""

from __future__ import annotations

import csv
import statistics
from pathlib import Path

from herd.evaluation.paper_tables import ENV_TITLES, ENVIRONMENTS
from herd.evaluation.seed_spread import mean_se, plus_minus

HERE = Path(__file__).resolve().parent
RUNS = HERE.parent / "tables_60k" / "runs"
SEEDS = (0, 1, 2)


def room_means(episodes: Path) -> dict[str, dict[str, float]]:
    """room -> mean boxes and distance of the HeRD policy's episodes in one episodes.csv."""
    rows: dict[str, list[dict[str, str]]] = {}
    with episodes.open() as f:
        for row in csv.DictReader(f):
            if row["policy"] == "herd":
                rows.setdefault(row["layout"], []).append(row)
    return {
        room: {k: statistics.mean(float(r[k]) for r in rs) for k in ("boxes", "distance")} for room, rs in rows.items()
    }


def own_episodes(seed: int) -> Path:
    """Seed's own evaluation on eval seed 1 (the best_step_* folder without an eval.seed suffix)."""
    return next(p for p in sorted((RUNS / f"herd_seed{seed}" / "eval").glob("best_step_*")) if "+" not in p.name)


def main() -> None:
    pairs = {
        s: (
            room_means(own_episodes(s) / "episodes.csv"),
            room_means(HERE / "cross_eval" / f"herd_seed{s}_q_strategic_low" / "episodes.csv"),
        )
        for s in SEEDS
        if (HERE / "cross_eval" / f"herd_seed{s}_q_strategic_low" / "episodes.csv").is_file()
    }
    print("`python experiments/strategic_60k/cross_eval.py`\n")
    print(
        f"Training seeds {', '.join(map(str, pairs))}; eval seed 1, 20 episodes per room. "
        "Cells: own low level -> strategic.\n"
    )
    print("| room | " + " | ".join(f"seed {s}: boxes, distance (m)" for s in pairs) + " | strategic − own distance |")
    print("|---|" + "---|" * (len(pairs) + 1))
    for room in ENVIRONMENTS:
        cells, diffs = [], []
        for own, swap in pairs.values():
            a, b = own[room], swap[room]
            cells.append(f"{a['boxes']:.2f} -> {b['boxes']:.2f}, {a['distance']:.0f} -> {b['distance']:.0f}")
            diffs.append(b["distance"] - a["distance"])
        print(f"| {ENV_TITLES[room]} | " + " | ".join(cells) + f" | {plus_minus(*mean_se(diffs), 1, sign='+')} |")


if __name__ == "__main__":
    main()

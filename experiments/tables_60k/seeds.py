"""HeRD's lite-60k training seeds one by one, and their spread (issue 20: a difference inside it is not a finding).

    python experiments/tables_60k/seeds.py > experiments/tables_60k/seeds.md

From each shipped run's evaluations of its best checkpoint (runs/herd_seed*/eval/best_step_*[+eval.seed=2],
herd.evaluate's summary.json): boxes and the reference's chord distance per room on eval seeds 1 and 2,
then per room the mean over training seeds (each seed's mean over both eval seeds) with the standard
error over training seeds, against the paper's HeRD row.
"""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOMS = {"small_empty": (10.00, 115), "small_columns": (10.00, 114), "large_columns": (19.80, 339)}
ROOMS["large_divider"] = (19.60, 345)  # the paper's Table I HeRD row: boxes, distance (m)


def summaries(run: Path) -> dict[int, dict]:
    """Eval seed -> the herd policy's per-room statistics of the run's best checkpoint."""
    out = {}
    for folder in sorted(run.glob("eval/best_step_*")):
        seed = 2 if folder.name.endswith("+eval.seed=2") else 1
        out[seed] = json.loads((folder / "summary.json").read_text())["herd"]
    return out


def main() -> None:
    runs = sorted(HERE.glob("runs/herd_seed*"))
    print("| training seed | best at step | " + " | ".join(ROOMS) + " |")
    print("|---|---|" + "---|" * len(ROOMS))
    per_room: dict[str, list[tuple[float, float]]] = {room: [] for room in ROOMS}
    for run in runs:
        stats = summaries(run)
        step = json.loads((run / "checkpoints/best/score.json").read_text())["step"]
        cells = []
        for room in ROOMS:
            pairs = [(stats[e][room]["boxes_mean"], stats[e][room]["distance_mean"]) for e in (1, 2)]
            cells.append(" / ".join(f"{b:.2f}, {d:.0f} m" for b, d in pairs))
            per_room[room].append((statistics.mean(p[0] for p in pairs), statistics.mean(p[1] for p in pairs)))
        print(f"| {run.name.removeprefix('herd_seed')} | {step} | " + " | ".join(cells) + " |")
    print("\n(eval seed 1 / eval seed 2: boxes, distance; 20 episodes each)\n")
    print("| room | seeds | boxes (mean ± training-seed SE) | paper | distance (m) | paper | x paper |")
    print("|---|---|---|---|---|---|---|")
    for room, (paper_boxes, paper_distance) in ROOMS.items():
        values = per_room[room]
        n = len(values)

        def mean_se(xs: list[float], n: int = n) -> tuple[float, float]:
            return statistics.mean(xs), (statistics.stdev(xs) / math.sqrt(n) if n > 1 else float("nan"))

        (b, bse), (d, dse) = mean_se([v[0] for v in values]), mean_se([v[1] for v in values])
        print(
            f"| {room} | {n} | {b:.2f} ± {bse:.2f} | {paper_boxes:.2f} | {d:.0f} ± {dse:.0f} | {paper_distance} "
            f"| {d / paper_distance:.2f} |"
        )


if __name__ == "__main__":
    main()

"""equivalence/<mode>_seed<k>/eval_seed<e>/summary.json -> the per-seed table, each mode's mean with its
training-seed standard error (of the mean over training seeds of each seed's 20-episode mean), and the
difference of the second mode minus the first with the standard error of a difference of two independent
means. Runs may come from several folders (a new mode against a baseline committed elsewhere).

    python experiments/train_speed/equivalence_table.py experiments/train_speed/equivalence
    python experiments/train_speed/equivalence_table.py experiments/train_speed/equivalence \
        experiments/speed/update_learning --modes sync clbf16
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from pathlib import Path

from herd.evaluation.seed_spread import mean_se

MODES = ("sync", "overlap")


def load(root: Path) -> dict[tuple[str, int, int], tuple[float, float, int]]:
    """(mode, training seed, eval seed) -> (boxes, distance, best checkpoint's step)."""
    rows = {}
    for summary in sorted(root.glob("*_seed*/eval_seed*/summary.json")):
        run, eseed = summary.parent.parent.name, summary.parent.name.removeprefix("eval_seed")
        mode, seed = run.rsplit("_seed", 1)
        stats = json.loads(summary.read_text())["dqn"]["small_empty"]
        best = json.loads((summary.parent.parent / "checkpoints/best/score.json").read_text())["step"]
        rows[(mode, int(seed), int(eseed))] = (stats["boxes_mean"], stats["distance_mean"], best)
    return rows


def main(roots: list[str], modes: tuple[str, str] = MODES) -> None:
    rows = {k: v for root in roots for k, v in load(Path(root)).items() if k[0] in modes}
    first, second = modes
    print("| mode | training seed | best at step | eval seed 1: boxes / distance (m) | eval seed 2 |")
    print("|---|---|---|---|---|")
    for mode, seed in sorted({(m, s) for m, s, _ in rows}, key=lambda k: (modes.index(k[0]), k[1])):
        cells = [
            f"{rows[(mode, seed, e)][0]:.2f} / {rows[(mode, seed, e)][1]:.0f}" if (mode, seed, e) in rows else "-"
            for e in (1, 2)
        ]
        step = next(v[2] for (m, s, _), v in rows.items() if (m, s) == (mode, seed))
        print(f"| {mode} | {seed} | {step} | {cells[0]} | {cells[1]} |")
    print(
        f"\n| eval seed | {first}: seeds, boxes, distance (m) | {second}: seeds, boxes, distance (m) "
        f"| {second} - {first}: boxes | distance (m) |\n|---|---|---|---|---|"
    )
    for e in (1, 2, "both"):
        cells, stats = [], {}
        for mode in modes:
            per_seed = {}
            for (m, s, es), v in rows.items():
                if m == mode and (es == e or e == "both"):
                    per_seed.setdefault(s, []).append(v)
            if not per_seed:
                cells.append("-")
                continue
            # "both": each training seed's mean over its two eval seeds, then the spread over training seeds
            boxes = [statistics.mean(v[0] for v in vs) for vs in per_seed.values()]
            dist = [statistics.mean(v[1] for v in vs) for vs in per_seed.values()]
            stats[mode] = (mean_se(boxes), mean_se(dist))
            (b, bse), (d, dse) = stats[mode]
            cells.append(f"{len(per_seed)}, {b:.2f} ± {bse:.2f}, {d:.0f} ± {dse:.0f}")
        diff = ["-", "-"]
        if len(stats) == 2:
            diff = [
                f"{stats[second][k][0] - stats[first][k][0]:+.{p}f} ± "
                f"{math.hypot(stats[second][k][1], stats[first][k][1]):.{p}f}"
                for k, p in ((0, 2), (1, 0))
            ]
        print(f"| {e} | {cells[0]} | {cells[1]} | {diff[0]} | {diff[1]} |")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("roots", nargs="+", help="folders holding <mode>_seed<k>/eval_seed<e>/summary.json")
    parser.add_argument("--modes", nargs=2, default=list(MODES), help="the baseline mode, then the new one")
    args = parser.parse_args()
    main(args.roots, tuple(args.modes))

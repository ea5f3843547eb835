"""equivalence/<mode>_seed<k>/eval_seed<e>/summary.json -> the per-seed table and the mode means with
training-seed standard errors (the SE of the mean over training seeds of each seed's 20-episode mean)."""

import json
import math
import statistics
import sys
from pathlib import Path


def main(root: str) -> None:
    rows = {}
    for summary in sorted(Path(root).glob("*_seed*/eval_seed*/summary.json")):
        run, eseed = summary.parent.parent.name, summary.parent.name.removeprefix("eval_seed")
        mode, seed = run.rsplit("_seed", 1)
        stats = json.loads(summary.read_text())["dqn"]["small_empty"]
        best = json.loads((summary.parent.parent / "checkpoints/best/score.json").read_text())["step"]
        rows[(mode, int(seed), int(eseed))] = (stats["boxes_mean"], stats["distance_mean"], best)
    print("| collector | training seed | best at step | eval seed 1: boxes / distance (m) | eval seed 2 |")
    print("|---|---|---|---|---|")
    for mode, seed in sorted({(m, s) for m, s, _ in rows}):
        cells = [
            f"{rows[(mode, seed, e)][0]:.2f} / {rows[(mode, seed, e)][1]:.0f}" if (mode, seed, e) in rows else "-"
            for e in (1, 2)
        ]
        print(f"| {mode} | {seed} | {rows[(mode, seed, 1)][2]} | {cells[0]} | {cells[1]} |")
    print("\n| collector | eval seed | seeds | boxes (mean ± training-seed SE) | distance (m) |\n|---|---|---|---|---|")
    for mode in ("sync", "overlap"):
        for e in (1, 2):
            vals = [v for (m, _, es), v in rows.items() if m == mode and es == e]
            if not vals:
                continue

            def mse(xs):
                return statistics.mean(xs), (statistics.stdev(xs) / math.sqrt(len(xs)) if len(xs) > 1 else float("nan"))

            (b, bse), (d, dse) = mse([v[0] for v in vals]), mse([v[1] for v in vals])
            print(f"| {mode} | {e} | {len(vals)} | {b:.2f} ± {bse:.2f} | {d:.0f} ± {dse:.0f} |")


if __name__ == "__main__":
    main(sys.argv[1])

"""Every row of the lite-60k tables seed by seed, and its training-seed spread (issue 20: a difference
inside that spread is not a finding).

    python experiments/tables_60k/seeds.py > experiments/tables_60k/seeds.md

Read from the tables' own CSVs (tables_seed{1,2}/table{1,2}.csv, herd.tables' per-training-seed columns),
so it cannot go stale when a run is added. A training seed's value in a room is the mean of its two
evaluations (eval seeds 1 and 2, 20 episodes each); a row's value is the mean over its training seeds with
the standard error over them. "Distance" is the reference's chord sum, what the paper reports; odometry
is the integrated path length beside it. Differences to HeRD carry both rows' training-seed errors,
sqrt(se_a^2 + se_b^2), and are called inside the spread when smaller than twice that.
"""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

from herd.evaluation import targets
from herd.evaluation.paper_tables import ENV_TITLES, ENVIRONMENTS, LABELS, PAPER, TABLE1, TABLE2
from herd.evaluation.seed_spread import mean_se, plus_minus

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]  # runs.json names checkpoints from the repository root
EVAL_SEEDS = (1, 2)
METRICS = ("boxes", "distance", "odometry")
Cell = dict[str, dict[int, float]]  # metric -> training seed -> mean over both eval seeds


def read_cells(root: Path = HERE) -> dict[tuple[str, str], Cell]:
    """{(experiment, room): metric -> training seed -> value}, averaged over the eval seeds that have it."""
    values: dict[tuple[str, str], dict[str, dict[int, list[float]]]] = {}
    for eval_seed in EVAL_SEEDS:
        folder = root / f"tables_seed{eval_seed}"
        if not folder.is_dir():
            continue
        for key, cell in targets.read_cells(folder).items():
            for metric in METRICS:
                per_seed = getattr(cell, f"{metric}_per_seed")
                for seed, value in zip(cell.training_seeds, per_seed, strict=False):
                    values.setdefault(key, {}).setdefault(metric, {}).setdefault(seed, []).append(value)
    return {
        key: {m: {s: statistics.mean(v) for s, v in sorted(per.items())} for m, per in cell.items()}
        for key, cell in values.items()
    }


def best_steps(root: Path = HERE) -> dict[tuple[str, int, str], int]:
    """(experiment, training seed, training layout) -> the step of the best checkpoint the tables evaluated."""
    out = {}
    for run in json.loads((root / "tables_seed1" / "runs.json").read_text())["runs"]:
        score = json.loads((ROOT / run["checkpoint"] / "score.json").read_text())
        out[(run["experiment"], run["training_seed"], run["training_layout"])] = int(score["step"])
    return out


def main() -> None:
    cells = read_cells()
    experiments = [e for e in (*TABLE1, *TABLE2[1:]) if any(k[0] == e for k in cells)]
    steps = best_steps()
    print("## Seed by seed (boxes, distance m; each the mean of eval seeds 1 and 2, 20 episodes each)\n")
    print("| row | training seed | best at step | " + " | ".join(ENV_TITLES[r] for r in ENVIRONMENTS) + " |")
    print("|---|---|---|" + "---|" * len(ENVIRONMENTS))
    for experiment in experiments:
        seeds = sorted({s for (e, _), c in cells.items() if e == experiment for s in c["boxes"]})
        for seed in seeds:
            row, best = [], []
            for room in ENVIRONMENTS:
                c = cells.get((experiment, room))
                if c is None or seed not in c["boxes"]:
                    row.append("")
                    continue
                row.append(f"{c['boxes'][seed]:.2f}, {c['distance'][seed]:.0f} m")
                layout = room if experiment == "sam" else "large_mixed"
                best.append(str(steps.get((experiment, seed, layout), "?")))
            step_cell = best[0] if len(set(best)) == 1 else " / ".join(best)
            print(f"| {LABELS[experiment]} | {seed} | {step_cell} | " + " | ".join(row) + " |")
    print("\n## Each row: mean ± standard error over training seeds\n")
    print("| row | room | seeds | boxes | paper | distance (m) | paper | x paper | odometry (m) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for experiment in experiments:
        for room in ENVIRONMENTS:
            c = cells.get((experiment, room))
            if c is None:
                continue
            (b, bse), (d, dse) = mean_se(c["boxes"].values()), mean_se(c["distance"].values())
            odometry = plus_minus(*mean_se(c["odometry"].values()), 0) if c.get("odometry") else "-"
            paper = PAPER[experiment][room]
            print(
                f"| {LABELS[experiment]} | {ENV_TITLES[room]} | {len(c['boxes'])} | {plus_minus(b, bse, 2)} | "
                f"{paper[0]:.2f} | {plus_minus(d, dse, 0)} | {paper[2]} | {d / paper[2]:.2f} | {odometry} |"
            )
    print("\n## Against HeRD: row minus HeRD ± the two rows' training-seed errors (paper's difference)\n")
    print("| row | room | seeds row / HeRD | boxes | paper | distance (m) | paper | boxes, distance inside 2 SE |")
    print("|---|---|---|---|---|---|---|---|")
    for experiment in experiments:
        if experiment == "herd":
            continue
        for room in ENVIRONMENTS:
            a, h = cells.get((experiment, room)), cells.get(("herd", room))
            if a is None or h is None:
                continue
            diffs, inside = [], []
            for metric in ("boxes", "distance"):
                (ma, sa), (mh, sh) = mean_se(a[metric].values()), mean_se(h[metric].values())
                se = math.sqrt(sa**2 + sh**2)
                diffs.append((ma - mh, se))
                inside.append("?" if math.isnan(se) else ("yes" if abs(ma - mh) < 2 * se else "no"))
            pa, ph = PAPER[experiment][room], PAPER["herd"][room]
            (db, sb), (dd, sd) = diffs
            print(
                f"| {LABELS[experiment]} | {ENV_TITLES[room]} | {len(a['boxes'])} / {len(h['boxes'])} | "
                f"{plus_minus(db, sb, 2, '+')} | {pa[0] - ph[0]:+.2f} | "
                f"{plus_minus(dd, sd, 0, '+')} | {pa[2] - ph[2]:+.0f} | "
                f"{', '.join(inside)} |"
            )
    print("\n(`?`: a row with one training seed has no spread to compare against.)")


if __name__ == "__main__":
    main()

"""HeRD trained with the DDPM-15 sampler against the lite-60k HeRD rows trained with DDIM-15 (issue 20).

    python experiments/herd_sampler/compare.py > experiments/herd_sampler/results.md

Per room: boxes, the reference's chord distance (the paper's figure), odometry, steps per box and metres
per step (herd.evaluation.step_ratios) of every training seed's best checkpoint, each seed over its 40
episodes (eval seeds 1 and 2, 20 each); a row is the mean over its training seeds ± their standard error.
The DDIM rows are experiments/tables_60k/runs/herd_seed*, the DDPM rows runs/ddpm_seed* here.
"""

from __future__ import annotations

import csv
import json
import statistics
from pathlib import Path

from herd.evaluation.paper_tables import ENV_TITLES, ENVIRONMENTS, PAPER
from herd.evaluation.seed_spread import mean_se, plus_minus
from herd.evaluation.step_ratios import step_ratios

HERE = Path(__file__).resolve().parent
ROWS = {  # row -> its run folders
    "HeRD, DDIM-15 (tables_60k)": sorted((HERE.parent / "tables_60k" / "runs").glob("herd_seed*")),
    "HeRD, DDPM-15 (here)": sorted((HERE / "runs").glob("ddpm_seed*")),
}
COLUMNS = ("boxes", "distance", "odometry", "steps per box", "m per step")


def seed_values(run: Path) -> dict[str, dict[str, float]]:
    """room -> COLUMNS for one run's best checkpoint, over every evaluation of it in eval/ (eval seeds 1, 2)."""
    config = json.loads((run / "checkpoints" / "best" / "config.json").read_text())
    by_room: dict[str, list[dict[str, str]]] = {}
    for episodes in sorted((run / "eval").glob("best_step_*/episodes.csv")):
        with episodes.open() as f:
            for row in csv.DictReader(f):
                by_room.setdefault(row["layout"], []).append(row)
    out = {}
    for room, rows in by_room.items():
        ratios = step_ratios(rows, float(config["reward"]["collision"]))
        out[room] = {
            "boxes": ratios["boxes"],
            "distance": statistics.mean(float(r["distance"]) for r in rows),
            "odometry": statistics.mean(float(r["odometry"]) for r in rows),
            "steps per box": ratios["steps per box"],
            "m per step": ratios["m per step"],
            "sampler": config["diffusion"]["sampler"],
            "episodes": len(rows),
        }
    return out


def main() -> None:
    values = {name: {run.name: seed_values(run) for run in runs} for name, runs in ROWS.items()}
    print("# HeRD's sampler, trained: DDPM-15 (the reference code's) against DDIM-15 (the paper's text)\n")
    print("`python experiments/herd_sampler/compare.py`; mean over training seeds ± their standard error, each")
    print("seed's best checkpoint over eval seeds 1 and 2 (20 episodes each). Distance is the reference's chord")
    print("sum (the paper's figure).\n")
    for name, runs in values.items():
        for run, rooms in runs.items():
            samplers = {v["sampler"] for v in rooms.values()}
            episodes = sorted({v["episodes"] for v in rooms.values()})
            print(f"- {name}: `{run}`, sampler {', '.join(sorted(samplers))}, {episodes} episodes per room")
    print()
    print("| room | row | seeds | " + " | ".join(COLUMNS) + " |")
    print("|---|---|---|" + "---|" * len(COLUMNS))
    for room in ENVIRONMENTS:
        for name, runs in values.items():
            seeds = [rooms[room] for rooms in runs.values() if room in rooms]
            if not seeds:
                continue
            cells = [
                plus_minus(*mean_se(s[c] for s in seeds), 2 if c in ("boxes", "m per step") else 1) for c in COLUMNS
            ]
            print(f"| {ENV_TITLES[room]} | {name} | {len(seeds)} | " + " | ".join(cells) + " |")
        boxes, _, distance, _ = PAPER["herd"][room]
        print(f"| {ENV_TITLES[room]} | the paper's HeRD | | {boxes:.2f} | {distance:.0f} | | | |")


if __name__ == "__main__":
    main()

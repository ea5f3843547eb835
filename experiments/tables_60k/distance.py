"""Where each row's distance goes: high-level steps per box times metres per step (issue 20's distance gap).

    python experiments/tables_60k/distance.py > experiments/tables_60k/distance.md

A row can drive more per box either by taking more high-level decisions per box (the Q-network's choice
of goals) or by driving further on each (how far its goals lie and what its low level drives to reach
them). This splits chord distance per box (the reference's measure, the paper's figure) into those two
factors, with odometry beside it (herd.evaluation.step_ratios), from the `episodes.csv` of every
evaluation the tables used (runs.json of tables_seed1 and tables_seed2). A training seed's value is over
its 40 episodes (eval seeds 1 and 2, 20 each); a row's value is the mean over its training seeds ± the
standard error over them. The paper gives no step counts, so only its metres per box stand beside ours.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

from herd.evaluation.paper_tables import ENV_TITLES, ENVIRONMENTS, LABELS, PAPER, TABLE1, TABLE2
from herd.evaluation.seed_spread import mean_se, plus_minus
from herd.evaluation.step_ratios import RATIOS, step_ratios

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]  # runs.json names folders from the repository root
EVAL_SEEDS = (1, 2)
Episodes = dict[int, list[dict[str, str]]]  # training seed -> the episodes of every evaluation the tables read


def episodes_by_seed() -> tuple[dict[tuple[str, str], Episodes], dict[str, float]]:
    """{(experiment, room): Episodes}, and each experiment's collision penalty (its runs' reward.collision)."""
    out: dict[tuple[str, str], Episodes] = {}
    penalties: dict[str, set[float]] = {}
    for eval_seed in EVAL_SEEDS:
        listing = HERE / f"tables_seed{eval_seed}" / "runs.json"
        if not listing.is_file():
            continue
        for run in json.loads(listing.read_text())["runs"]:
            config = json.loads((ROOT / run["checkpoint"] / "config.json").read_text())
            penalties.setdefault(run["experiment"], set()).add(float(config["reward"]["collision"]))
            with (ROOT / run["eval_dir"] / "episodes.csv").open() as f:
                for row in csv.DictReader(f):
                    key = (run["experiment"], row["layout"])
                    out.setdefault(key, {}).setdefault(run["training_seed"], []).append(row)
    mixed = {e: sorted(p) for e, p in penalties.items() if len(p) > 1}
    if mixed:
        raise ValueError(f"runs of one row trained with different collision penalties: {mixed}")
    return out, {e: p.pop() for e, p in penalties.items()}


DIGITS = {"boxes": 2, "chord / odometry": 2, "m per step": 2, "steps per box": 1}


def _cell(values: list[float], column: str) -> str:
    share = column.endswith("share")
    scale, digits = (100.0, 1) if share else (1.0, DIGITS.get(column, 1))
    text = plus_minus(*mean_se(v * scale for v in values), digits)
    return text + (" %" if share else "")


def main() -> None:
    cells, penalties = episodes_by_seed()
    experiments = [e for e in (*TABLE1, *TABLE2[1:]) if any(k[0] == e for k in cells)]
    print("# Where the distance goes (lite-60k, best checkpoints, eval seeds 1 and 2)\n")
    print("`python experiments/tables_60k/distance.py > experiments/tables_60k/distance.md`. Chord distance per")
    print("box = steps per box x metres per step. Mean over training seeds ± their standard error; shares are of")
    print("high-level steps (collision: the step ended in a collision penalty; stall: chord under 5 cm; near-goal:")
    print("the goal lay inside the controller's 0.6 m arrival radius).\n")
    for room in ENVIRONMENTS:
        print(f"## {ENV_TITLES[room]}\n")
        print("| row | seeds | " + " | ".join(RATIOS) + " | paper: m per box |")
        print("|---|---|" + "---|" * len(RATIOS) + "---|")
        for experiment in experiments:
            per_seed = cells.get((experiment, room))
            if not per_seed:
                continue
            ratios = [step_ratios(rows, penalties[experiment]) for _, rows in sorted(per_seed.items())]
            boxes, _, distance, _ = PAPER[experiment][room]
            row = [_cell([r[c] for r in ratios], c) for c in RATIOS]
            print(f"| {LABELS[experiment]} | {len(ratios)} | " + " | ".join(row) + f" | {distance / boxes:.1f} |")
        print()


if __name__ == "__main__":
    main()

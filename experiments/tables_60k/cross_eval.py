"""Where the lite-60k HeRD's distance goes: its best checkpoint under other low levels (issue 20).

    bash experiments/tables_60k/cross_eval.sh            # the evaluations (eval seed 1, 20 episodes per room)
    python experiments/tables_60k/cross_eval.py > experiments/tables_60k/cross_eval.md

One row per evaluation and room, from herd.evaluate's episodes.csv: boxes, the reference's chord distance,
odometry, steps, metres (chord) per step, and the shares of steps that collide (the -0.25 collision term),
stall (under 5 cm) or aim inside the 0.6 m arrival radius. In the HeRD rows the same Q-network chooses every
goal; only the path to it changes, so a difference between those rows is the low level's. The last rows
put only diffusion seed 0's Q-network under its own routing and under HeRD's.
"""

from __future__ import annotations

import csv
import json
import statistics
from pathlib import Path

from herd.evaluation.step_ratios import step_ratios

HERE = Path(__file__).resolve().parent
# the reward per step whose robot touched a static obstacle, as the evaluated run was trained (-0.25, reference §7)
TRAINED = json.loads((HERE / "runs/herd_seed0/checkpoints/best/config.json").read_text())
COLLISION_PENALTY = -float(TRAINED["reward"]["collision"])
EVALS = (  # (row, folder under HERE, what changes)
    ("HeRD as trained", "runs/herd_seed0/eval/best_step_00040165", "shortest path for pushes, else DDIM-15 diffusion"),
    ("DDPM-15 sampler", "cross_eval/ddpm", "`--set diffusion.sampler=ddpm`: the reference code's sampler"),
    ("only diffusion", "cross_eval/only_diffusion", "`--policy-type q_diffusion`: a diffusion path for every goal"),
    ("shortest path", "cross_eval/shortest_path", "`--policy-type spatial_q --set env.low_level=spfa`: SAM's"),
    ("SAM (its own Q)", "cross_eval/sam_small_empty_seed0", "sam_small_empty seed 0's best (SmallEmpty)"),
    ("only diffusion's Q, as trained", "runs/only_diffusion_seed0/eval/best_step_00050025", "its own routing"),
    ("only diffusion's Q, HeRD's routing", "cross_eval/only_diffusion_q_herd_small", "`--policy-type herd`"),
    ("only diffusion's Q, HeRD's routing", "cross_eval/only_diffusion_q_herd_large", "the same, large rooms"),
)
ROOMS = ("small_empty", "small_columns", "large_columns", "large_divider")


def room_rows(path: Path) -> dict[str, list[dict[str, str]]]:
    """episodes.csv rows of one evaluation, by room."""
    by_room: dict[str, list[dict[str, str]]] = {}
    for row in csv.DictReader((path / "episodes.csv").open()):
        by_room.setdefault(row["layout"], []).append(row)
    return by_room


def cells(rows: list[dict[str, str]]) -> list[str]:
    """The table's cells for one room's episodes: means per episode, then herd.evaluation.step_ratios."""

    def mean(key: str) -> float:
        return statistics.mean(float(r[key]) for r in rows)

    ratios = step_ratios(rows, -COLLISION_PENALTY)
    return [
        f"{mean('boxes'):.2f}",
        f"{mean('distance'):.0f}",
        f"{mean('odometry'):.0f}",
        f"{mean('steps'):.0f}",
        f"{ratios['m per step']:.2f}",
        f"{ratios['collision share']:.2f}",
        f"{ratios['stall share']:.3f}",
        f"{ratios['near-goal share']:.3f}",
    ]


def main() -> None:
    print(
        "| room | low level | episodes | boxes | distance (m) | odometry (m) | steps | m per step "
        "| collision share | stall share | near-goal share |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    done = [(name, HERE / folder) for name, folder, _ in EVALS if (HERE / folder / "episodes.csv").is_file()]
    evals = [(name, room_rows(path)) for name, path in done]
    for room in ROOMS:
        for name, by_room in evals:
            if room in by_room:
                print(f"| {room} | {name} | {len(by_room[room])} | " + " | ".join(cells(by_room[room])) + " |")
    print()
    for name, folder, what in EVALS:
        print(f"- {name}: {what} (`{folder}`)")


if __name__ == "__main__":
    main()

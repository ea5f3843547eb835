"""Rows of shipped runs compared seed by seed: each training seed's best checkpoint over its evaluations.

Issue 20's side experiments (the sampler, the training room, the Q-network's width) each set a few runs
beside the lite-60k HeRD rows. All read the runs the same way, from the `episodes.csv` files that
herd.evaluate left in each run's `eval/best_step_*` folders (eval seeds 1 and 2, 20 episodes each), so the
reading lives here once.
"""

from __future__ import annotations

import csv
import json
import math
import statistics
from collections.abc import Mapping, Sequence
from pathlib import Path

from herd.evaluation.paper_tables import ENV_TITLES, ENVIRONMENTS, LABELS, PAPER
from herd.evaluation.seed_spread import mean_se, plus_minus
from herd.evaluation.step_ratios import step_ratios

COLUMNS = ("boxes", "distance", "odometry", "steps per box", "m per step")
DIGITS = {"boxes": 2, "m per step": 2}  # the rest at one decimal
SeedValues = dict[str, dict[str, float | str | int]]  # room -> column (and "sampler", "qnet", "episodes") -> value


def qnet_label(qnet: Mapping) -> str:
    """A config's Q-network in a few words: its preset, and for `lite` the widths and blocks per level."""
    kwargs = qnet.get("kwargs") or {}
    if qnet["name"] != "lite" or "widths" not in kwargs:
        return str(qnet["name"])
    widths = "/".join(str(w) for w in kwargs["widths"])
    blocks = "/".join(str(b) for b in kwargs.get("blocks", ()))
    return f"lite {widths}" + (f" ({blocks} blocks)" if blocks else "")


def seed_values(run: Path) -> SeedValues:
    """room -> COLUMNS for one run's best checkpoint, over every evaluation of it in eval/."""
    run = Path(run)
    config = json.loads((run / "checkpoints" / "best" / "config.json").read_text())
    by_room: dict[str, list[dict[str, str]]] = {}
    for episodes in sorted((run / "eval").glob("best_step_*/episodes.csv")):
        with episodes.open() as f:
            for row in csv.DictReader(f):
                by_room.setdefault(row["layout"], []).append(row)
    if not by_room:
        raise FileNotFoundError(f"{run}: no eval/best_step_*/episodes.csv (evaluate its best checkpoint first)")
    out: SeedValues = {}
    for room, rows in by_room.items():
        ratios = step_ratios(rows, float(config["reward"]["collision"]))
        out[room] = {
            "boxes": ratios["boxes"],
            "distance": statistics.mean(float(r["distance"]) for r in rows),
            "odometry": statistics.mean(float(r["odometry"]) for r in rows),
            "steps per box": ratios["steps per box"],
            "m per step": ratios["m per step"],
            "sampler": (config.get("diffusion") or {}).get("sampler", "none"),  # SAM runs have no low level
            "qnet": qnet_label(config["qnet"]),
            "episodes": len(rows),
        }
    return out


def read_rows(rows: Mapping[str, Sequence[Path]]) -> dict[str, dict[str, SeedValues]]:
    """Row label -> run folder name -> seed_values, for every run folder of every row."""
    return {label: {run.name: seed_values(run) for run in runs} for label, runs in rows.items()}


def intro_lines(command: str) -> list[str]:
    """The method paragraph above such a comparison, naming the command that printed it."""
    return [
        f"`{command}`",
        "",
        "Mean over training seeds ± their standard error, each seed's best checkpoint over eval seeds 1 and 2",
        "(20 episodes each). Distance is the reference's chord sum (the paper's figure).",
        "",
    ]


def run_lines(values: Mapping[str, Mapping[str, SeedValues]]) -> list[str]:
    """One markdown bullet per run: its row, folder, sampler, Q-network and episodes per room (what was read)."""
    lines = []
    for label, runs in values.items():
        for run, rooms in runs.items():
            samplers = ", ".join(sorted({str(v["sampler"]) for v in rooms.values()}))
            qnets = ", ".join(sorted({str(v["qnet"]) for v in rooms.values()}))
            episodes = sorted({int(v["episodes"]) for v in rooms.values()})
            lines.append(f"- {label}: `{run}`, sampler {samplers}, Q-network {qnets}, {episodes} episodes per room")
    return lines


def schedule_lines(rows: Mapping[str, Sequence[Path]]) -> list[str]:
    """One markdown bullet per run: how far it trained and where its best checkpoint is (a wall limit may have
    cut it short), from the wall_clock.json and score.json that experiments/ship_run.sh leaves."""
    lines = []
    for label, runs in rows.items():
        for run in runs:
            reached = json.loads((Path(run) / "wall_clock.json").read_text())
            best = json.loads((Path(run) / "checkpoints" / "best" / "score.json").read_text())
            lines.append(
                f"- {label}: `{Path(run).name}` trained to step {reached['env_steps']:,} in {reached['wall_minutes']}"
                f" min; best checkpoint at {int(best['step']):,}"
            )
    return lines


def table_lines(values: Mapping[str, Mapping[str, SeedValues]], paper_row: str = "herd") -> list[str]:
    """Markdown table: per room, each row's mean over its training seeds ± their SE, then the paper's row."""
    lines = ["| room | row | seeds | " + " | ".join(COLUMNS) + " |", "|---|---|---|" + "---|" * len(COLUMNS)]
    for room in ENVIRONMENTS:
        for label, runs in values.items():
            seeds = [rooms[room] for rooms in runs.values() if room in rooms]
            if not seeds:
                continue
            cells = [plus_minus(*mean_se(float(s[c]) for s in seeds), DIGITS.get(c, 1)) for c in COLUMNS]
            lines.append(f"| {ENV_TITLES[room]} | {label} | {len(seeds)} | " + " | ".join(cells) + " |")
        boxes, _, distance, _ = PAPER[paper_row][room]
        lines.append(f"| {ENV_TITLES[room]} | the paper's {LABELS[paper_row]} | | {boxes:.2f} | {distance:.0f} | | | |")
    return lines


def difference_lines(
    values: Mapping[str, Mapping[str, SeedValues]], row: str, base: str, columns: Sequence[str] = COLUMNS[:3]
) -> list[str]:
    """Markdown table of `row` − `base` per room, ± sqrt(se_row² + se_base²) over training seeds; a
    difference under twice that is marked as inside the seeds' spread (nothing is marked where a row has one seed)."""
    lines = ["| room | " + " | ".join(columns) + " |", "|---|" + "---|" * len(columns)]
    for room in ENVIRONMENTS:
        cells = []
        for column in columns:
            (a, se_a), (b, se_b) = (
                mean_se(float(rooms[room][column]) for rooms in values[label].values() if room in rooms)
                for label in (row, base)
            )
            se = math.hypot(se_a, se_b)
            inside = "" if math.isnan(se) or abs(a - b) >= 2 * se else " (inside the spread)"
            cells.append(plus_minus(a - b, se, DIGITS.get(column, 1), sign="+") + inside)
        lines.append(f"| {ENV_TITLES[room]} | " + " | ".join(cells) + " |")
    return lines


def comparison_report(
    title: str,
    command: str,
    rows: Mapping[str, Sequence[Path]],
    schedule: bool = True,
    difference: tuple[str, str, str, Sequence[str]] | None = None,
) -> str:
    """A side experiment's whole results.md: its title, the method paragraph naming `command`, what was read
    (and, with `schedule`, how far each run trained), the per-room table, and with `difference` =
    (row, base, heading, columns) a section of row − base."""
    values = read_rows(rows)
    lines = [f"# {title}", "", *intro_lines(command), *run_lines(values)]
    lines += [*(schedule_lines(rows) if schedule else []), "", *table_lines(values)]
    if difference is not None:
        row, base, heading, columns = difference
        lines += ["", f"## {heading}", "", *difference_lines(values, row, base, columns)]
    return "\n".join(lines) + "\n"

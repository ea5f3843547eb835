"""`python -m herd.tables ... --iqm`: beside Tables I and II, each method's interquartile mean over its
training runs and the environments, with a stratified-bootstrap 95% interval (herd.evaluation.interval).

Why: the tables pool episodes (mean ± std), so two or three training seeds look like 40 or 60 samples;
here the unit is the training run, as rliable reports few-seed results. A run's score in an environment
is that seed's mean over its episodes; scores from different rooms are put on one scale before pooling:
boxes as the fraction of the room's boxes (10 small, 20 large), distance over the paper's HeRD mean
distance in that room (1.00: the paper's HeRD).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from herd.evaluation.interval import Interval, stratified_bootstrap
from herd.evaluation.paper_tables import ENV_TITLES, EXPERIMENTS, LABELS, PAPER, write_atomic
from herd.world.layout import NUM_BOXES

REPS = 2000  # bootstrap replicates
SEED = 0  # the bootstrap's generator: the table is the same on every invocation
CSV_FIELDS = (
    "experiment",
    "method",
    "environments",
    "runs",
    "boxes_fraction_iqm",
    "boxes_fraction_low",
    "boxes_fraction_high",
    "distance_ratio_iqm",
    "distance_ratio_low",
    "distance_ratio_high",
)


def room_boxes(environment: str) -> int:
    """The boxes of a paper environment: small_* rooms hold 10, large_* rooms 20."""
    return NUM_BOXES[environment.split("_", 1)[0]]


def scores(cells: dict[str, dict[str, Any]], metric: str) -> list[list[float]]:
    """One stratum per environment (in the paper's order), one normalised score per training seed."""
    strata = []
    for env, cell in cells.items():
        per_seed = cell[f"{metric}_per_seed"]
        scale = room_boxes(env) if metric == "boxes" else PAPER["herd"][env][2]
        strata.append([value / scale for value in per_seed])
    return strata


def iqm_rows(pooled: dict, experiments: Sequence[str] = EXPERIMENTS) -> list[dict[str, Any]]:
    """A row per experiment with runs in `pooled` (herd.evaluation.paper_tables.pool's output)."""
    rows = []
    for experiment in experiments:
        cells = {env: pooled[experiment][env] for env in ENV_TITLES if env in pooled.get(experiment, {})}
        if not cells:
            continue
        boxes = stratified_bootstrap(scores(cells, "boxes"), REPS, seed=SEED)
        distance = stratified_bootstrap(scores(cells, "distance"), REPS, seed=SEED)
        rows.append(
            {
                "experiment": experiment,
                "method": LABELS[experiment],
                "environments": ";".join(ENV_TITLES[e] for e in cells),
                "runs": boxes.runs,
                **_columns("boxes_fraction", boxes),
                **_columns("distance_ratio", distance),
            }
        )
    return rows


def _columns(prefix: str, interval: Interval) -> dict[str, float]:
    return {f"{prefix}_iqm": interval.estimate, f"{prefix}_low": interval.low, f"{prefix}_high": interval.high}


def markdown(rows: Sequence[dict[str, Any]], episodes: int) -> str:
    lines = [
        "### Interquartile mean over training runs and environments, 95% stratified-bootstrap interval",
        "",
        "| method | environments | runs | boxes delivered (fraction of the room's) | distance / paper HeRD's |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['method']} | {r['environments'].replace(';', ', ')} | {r['runs']} "
            f"| {_cell(r, 'boxes_fraction')} | {_cell(r, 'distance_ratio')} |"
        )
    if not rows:
        lines.append("| (no runs given) | | | | |")
    lines += [
        "",
        f"A run's score in an environment: one training seed's mean over its {episodes} episodes there; runs: "
        "training seeds x environments. IQM: the mean of the middle half of those scores (rliable's aggregate, "
        "Agarwal et al. 2021); interval: 95% percentile bootstrap over the runs, resampled within each "
        f"environment ({REPS} replicates, generator seed {SEED}). Boxes over the room's 10 or 20; distance over "
        "the paper's HeRD mean in that room (Table I), so 1.00 drives as far as the paper's HeRD.",
    ]
    return "\n".join(lines) + "\n"


def _cell(row: dict[str, Any], prefix: str) -> str:
    return f"{row[f'{prefix}_iqm']:.2f} [{row[f'{prefix}_low']:.2f}, {row[f'{prefix}_high']:.2f}]"


def write_iqm(pooled: dict, out: Path, episodes: int, experiments: Sequence[str] = EXPERIMENTS) -> str:
    """iqm.md and iqm.csv in `out`; returns the Markdown."""
    rows = iqm_rows(pooled, experiments)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=CSV_FIELDS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    text = markdown(rows, episodes)
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / "iqm.csv", buf.getvalue())
    write_atomic(out / "iqm.md", text)
    return text

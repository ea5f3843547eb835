"""Where a set of tables stands against the reproduction's targets, derived from the tables' own CSVs so
that it cannot go stale when a run is added (it was worked out by hand before).

    python -m herd.evaluation.targets TABLES_DIR [TABLES_DIR ...] [--out targets.md]

Each TABLES_DIR is a `python -m herd.tables` output (table1.csv, table2.csv; one evaluation seed each).
Per environment it reports HeRD minus SAM in boxes and distance with two standard errors: over episodes
(how sure the means are for these trained policies) and over training seeds (how sure they are for the
method; only where both rows have at least 2 seeds), the metres driven per delivered box, HeRD against the
paper's HeRD row, and, for Table II, each ablation minus HeRD beside the paper's difference and how many
pairs of methods order by distance as the paper's do. "Distance" is the reference's chord sum (what the
paper reports); the odometry (the integrated path length) is shown beside it where the tables have it.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import math
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from herd.evaluation.paper_tables import ENV_TITLES, ENVIRONMENTS, LABELS, PAPER, TABLE2, write_atomic

TITLE_TO_ENV = {title: env for env, title in ENV_TITLES.items()}


class TargetsError(ValueError):
    """Tables the comparison cannot be made from; the message is one line for the command's error."""


@dataclass(frozen=True)
class Cell:
    """One method in one environment, as a table's CSV row gives it."""

    experiment: str
    environment: str  # a layout name, e.g. small_empty
    boxes_mean: float
    boxes_std: float
    distance_mean: float
    distance_std: float
    episodes: int
    boxes_per_seed: tuple[float, ...]
    distance_per_seed: tuple[float, ...]
    odometry_mean: float | None = None  # None: a table written before odometry was a column
    training_seeds: tuple[int, ...] = ()  # the seeds behind the *_per_seed values, in their order
    odometry_per_seed: tuple[float, ...] = ()  # (): a table written before odometry was a column

    def mean(self, metric: str) -> float:
        return getattr(self, f"{metric}_mean")

    def episode_variance_of_mean(self, metric: str) -> float:
        return getattr(self, f"{metric}_std") ** 2 / self.episodes

    def seed_variance_of_mean(self, metric: str) -> float | None:
        """Variance of the seed means over the seed count; None with fewer than 2 training seeds."""
        per_seed = getattr(self, f"{metric}_per_seed")
        return statistics.variance(per_seed) / len(per_seed) if len(per_seed) >= 2 else None


def read_cells(tables_dir: Path) -> dict[tuple[str, str], Cell]:
    """{(experiment, layout): Cell} from table1.csv and table2.csv (HeRD's row is in both, identical)."""
    tables_dir = Path(tables_dir)
    paths = [tables_dir / f"{stem}.csv" for stem in ("table1", "table2")]
    if not any(p.is_file() for p in paths):
        raise TargetsError(f"{tables_dir}: no table1.csv or table2.csv (write them with python -m herd.tables)")
    cells: dict[tuple[str, str], Cell] = {}
    for path in (p for p in paths if p.is_file()):
        with open(path, newline="") as f:
            for row in csv.DictReader(f):
                try:
                    env = TITLE_TO_ENV[row["environment"]]
                    cell = Cell(
                        experiment=row["experiment"],
                        environment=env,
                        boxes_mean=float(row["boxes_mean"]),
                        boxes_std=float(row["boxes_std"]),
                        distance_mean=float(row["distance_mean"]),
                        distance_std=float(row["distance_std"]),
                        episodes=int(row["episodes"]),
                        boxes_per_seed=tuple(float(v) for v in row["boxes_per_seed"].split(";")),
                        distance_per_seed=tuple(float(v) for v in row["distance_per_seed"].split(";")),
                        odometry_mean=float(row["odometry_mean"]) if row.get("odometry_mean") else None,
                        training_seeds=tuple(int(v) for v in row["training_seeds"].split(";")),
                        odometry_per_seed=tuple(float(v) for v in (row.get("odometry_per_seed") or "").split(";") if v),
                    )
                except (KeyError, ValueError) as err:
                    raise TargetsError(f"{path}: a row is not a herd.tables row ({err!r})") from err
                cells[(cell.experiment, env)] = cell
    return cells


def difference(ours: Cell, baseline: Cell, metric: str) -> dict[str, float | None]:
    """ours - baseline in one metric, with its episode and training-seed standard errors."""
    seed_a, seed_b = ours.seed_variance_of_mean(metric), baseline.seed_variance_of_mean(metric)
    return {
        "diff": ours.mean(metric) - baseline.mean(metric),
        "se_episodes": math.sqrt(ours.episode_variance_of_mean(metric) + baseline.episode_variance_of_mean(metric)),
        "se_seeds": None if seed_a is None or seed_b is None else math.sqrt(seed_a + seed_b),
    }


def per_box(cell: Cell) -> float:
    """Metres driven per delivered box (ratio of the means; inf when nothing was delivered)."""
    return cell.distance_mean / cell.boxes_mean if cell.boxes_mean > 0 else math.inf


def _metres(value: float | None) -> str:
    return "-" if value is None else f"{value:.0f}"


def against_baseline(cells: dict, ours: str = "herd", baseline: str = "sam") -> list[dict]:
    """Per environment with both rows: the differences, per-box distance, and whether each target is met."""
    out = []
    for env in ENVIRONMENTS:
        a, b = cells.get((ours, env)), cells.get((baseline, env))
        if a is None or b is None:
            continue
        boxes, distance = difference(a, b, "boxes"), difference(a, b, "distance")
        out.append(
            {
                "environment": env,
                "boxes": boxes,
                "distance": distance,
                "per_box": (per_box(a), per_box(b)),
                "odometry": (a.odometry_mean, b.odometry_mean),
                "boxes_met": boxes["diff"] >= 0,
                "distance_met": distance["diff"] < 0,
                "seeds": (len(a.boxes_per_seed), len(b.boxes_per_seed)),
            }
        )
    return out


def distance_order_agreement(cells: dict, env: str, experiments: Sequence[str] = TABLE2) -> tuple[int, int, list]:
    """(agreeing, compared, disagreeing pairs): the pairs of methods with a row here whose order by mean
    distance is the paper's (the paper's Table II has no ties in distance)."""
    present = [e for e in experiments if (e, env) in cells]
    agree, compared, wrong = 0, 0, []
    for x, y in itertools.combinations(present, 2):
        paper = PAPER[x][env][2] - PAPER[y][env][2]
        compared += 1
        ours = cells[(x, env)].distance_mean - cells[(y, env)].distance_mean
        if (ours > 0) == (paper > 0) and ours != 0:
            agree += 1
        else:
            wrong.append((x, y))
    return agree, compared, wrong


def ablation_lines(cells: dict) -> list[str]:
    """Each ablation with a row here minus HeRD, beside the paper's same differences."""
    lines = [
        "",
        "Table II, each ablation minus HeRD (paper's difference in brackets):",
        "",
        "| ablation | environment | boxes | distance (m) |",
        "|---|---|---|---|",
    ]
    rows = 0
    for experiment in TABLE2[1:]:
        for env in ENVIRONMENTS:
            a, h = cells.get((experiment, env)), cells.get(("herd", env))
            if a is None or h is None:
                continue
            pa, ph = PAPER[experiment][env], PAPER["herd"][env]
            boxes = f"{a.boxes_mean - h.boxes_mean:+.2f} ({pa[0] - ph[0]:+.2f})"
            distance = f"{a.distance_mean - h.distance_mean:+.0f} ({pa[2] - ph[2]:+.0f})"
            lines.append(f"| {LABELS[experiment]} | {ENV_TITLES[env]} | {boxes} | {distance} |")
            rows += 1
    return lines if rows else []


def _signed(d: dict[str, float | None], digits: int) -> str:
    seeds = "" if d["se_seeds"] is None else f", seeds {d['se_seeds']:.{digits}f}"
    return f"{d['diff']:+.{digits}f} (se: episodes {d['se_episodes']:.{digits}f}{seeds})"


def markdown(by_seed: dict[str, dict]) -> str:
    """The report for tables evaluated on one or more evaluation seeds, keyed by a label for each."""
    lines = ["# Targets", ""]
    for label, cells in by_seed.items():
        comparison = against_baseline(cells)
        lines += [
            f"## {label}",
            "",
            "Target: per environment, HeRD delivers at least as many boxes as SAM and drives less.",
            "",
            "| environment | seeds HeRD / SAM | boxes HeRD − SAM | distance HeRD − SAM (m) | m per box HeRD / SAM "
            "| odometry HeRD / SAM (m) | boxes | distance |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for c in comparison:
            odometry = f"{_metres(c['odometry'][0])} / {_metres(c['odometry'][1])}"
            lines.append(
                f"| {ENV_TITLES[c['environment']]} | {c['seeds'][0]} / {c['seeds'][1]} | {_signed(c['boxes'], 2)} "
                f"| {_signed(c['distance'], 0)} | {c['per_box'][0]:.0f} / {c['per_box'][1]:.0f} | {odometry} "
                f"| {'met' if c['boxes_met'] else 'missed'} | {'met' if c['distance_met'] else 'missed'} |"
            )
        if not comparison:
            lines.append("| (no environment has both HeRD and SAM) | | | | | | | |")
        met = (sum(c["boxes_met"] for c in comparison), sum(c["distance_met"] for c in comparison))
        lines += ["", f"Boxes met in {met[0]} of {len(comparison)}, distance in {met[1]} of {len(comparison)}.", ""]
        lines += [
            "HeRD against the paper's HeRD row:",
            "",
            "| environment | boxes (paper) | distance m (paper) | odometry m |",
            "|---|---|---|---|",
        ]
        for env in ENVIRONMENTS:
            cell = cells.get(("herd", env))
            if cell is not None:
                p = PAPER["herd"][env]
                boxes, distance = f"{cell.boxes_mean:.2f} ({p[0]:.2f})", f"{cell.distance_mean:.0f} ({p[2]:.0f})"
                lines.append(f"| {ENV_TITLES[env]} | {boxes} | {distance} | {_metres(cell.odometry_mean)} |")
        lines += ablation_lines(cells)
        lines += ["", "Table II, order by distance against the paper's (pairs of methods with rows here):", ""]
        for env in ENVIRONMENTS:
            agree, compared, wrong = distance_order_agreement(cells, env)
            if compared:
                swapped = "; ".join(f"{LABELS[x]} / {LABELS[y]}" for x, y in wrong) or "none"
                lines.append(f"- {ENV_TITLES[env]}: {agree} of {compared} pairs as the paper's; swapped: {swapped}.")
        lines.append("")
    lines.append(
        "Standard errors of a difference: `episodes` from the pooled episodes' std (these trained policies); "
        "`seeds` from the spread of the training seeds' means (the method; shown where both rows have 2 or more)."
    )
    lines.append(
        "Distance: the reference's chord sum (per step, from each planned waypoint to where the robot stopped), "
        "what the paper reports and every target here uses; odometry: the integrated path length driven, mean "
        "per episode (`-`: tables written before it was a column)."
    )
    return "\n".join(lines) + "\n"


def label(tables_dir: Path) -> str:
    """`Eval seed N (folder)` from the folder's runs.json, else the folder."""
    record = Path(tables_dir) / "runs.json"
    if record.is_file():
        seed = json.loads(record.read_text()).get("eval_seed")
        if seed is not None:
            return f"Eval seed {seed} (`{tables_dir}`)"
    return f"`{tables_dir}`"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("tables", nargs="+", type=Path, help="herd.tables output folders, one per eval seed")
    parser.add_argument("--out", type=Path, help="write the report here (default: print it)")
    args = parser.parse_args(argv)
    try:
        by_seed = {label(path): read_cells(path) for path in args.tables}
    except TargetsError as err:
        parser.error(str(err))
    text = markdown(by_seed)
    if args.out is None:
        print(text, end="")
    else:
        write_atomic(args.out, text)
        print(f"written to {args.out}")


if __name__ == "__main__":
    main()

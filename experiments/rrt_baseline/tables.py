"""The RRT* baseline's tables from the episodes.csv files beside this file and the shipped tables_lite runs.

    .venv/bin/python experiments/rrt_baseline/tables.py      # writes tables.md beside this file

Table I rows (mean +/- population std, as herd.evaluation) for the rrt policy type, next to the shipped
SAM and HeRD rows (tables_lite/tables_seed1/table1.md, copied as they are), and a paired table: every
policy on the same first N rooms of eval seed 1 per environment (the layout ids are checked equal).
"""

from __future__ import annotations

import csv
import statistics
from pathlib import Path

HERE = Path(__file__).resolve().parent
RUNS = HERE.parent / "tables_lite" / "runs"
SHIPPED = HERE.parent / "tables_lite" / "tables_seed1" / "table1.md"
LAYOUTS = {"small_empty": "SmallEmpty", "small_columns": "SmallColumns", "large_columns": "LargeColumns",
           "large_divider": "LargeDivider"}  # fmt: skip
HERD = RUNS / "herd_seed0" / "eval" / "best_step_00020012" / "episodes.csv"
# the paired rows: (label, episodes.csv or a per-layout pattern, policy name in it)
PAIRED = [
    ("SAM seed 0 (its own room's Q-network)", "sam", None),
    ("HeRD seed 0 (diffusion)", HERD, "herd"),
    ("HeRD seed-0 Q, shortest path always", HERE / "shortest_path_control" / "episodes.csv", "dqn"),
    ("HeRD seed-0 Q + RRT* (`rrt`)", HERE / "results" / "episodes.csv", "rrt"),
    ("HeRD seed-0 Q + straight line (their code as committed)", HERE / "results_straight" / "episodes.csv", None),
    ("HeRD seed-0 Q + RRT*, boxes as discs", HERE / "results_obstacle" / "episodes.csv", None),
]


def _rows(path: Path) -> list[dict]:
    with path.open() as f:
        return list(csv.DictReader(f))


def _stat(values: list[float], digits: int) -> str:
    return f"{statistics.fmean(values):.{digits}f} ± {statistics.pstdev(values):.{digits}f}"


def _episodes(source, policy: str | None, layout: str, count: int) -> list[dict]:
    if source == "sam":
        folders = (RUNS / f"sam_{layout}_seed0" / "eval").glob("best_step_*")
        path = next(f for f in folders if "+" not in f.name) / "episodes.csv"  # eval seed 1: the plain name
    else:
        path = source
    rows = [r for r in _rows(path) if r["layout"] == layout and (policy is None or r["policy"] == policy)]
    return sorted(rows, key=lambda r: int(r["episode"]))[:count]


def main() -> None:
    rrt = _rows(HERE / "results" / "episodes.csv")
    count = max(int(r["episode"]) for r in rrt) + 1
    lines = ["### Table I: HeRD vs. baseline (SAM), with the RRT* baseline", ""]
    shipped = [line for line in SHIPPED.read_text().splitlines() if line.startswith("|")]
    lines += shipped
    for layout, name in LAYOUTS.items():
        eps = [r for r in rrt if r["layout"] == layout]
        boxes, dist = [float(r["boxes"]) for r in eps], [float(r["distance"]) for r in eps]
        lines.append(
            f"| RRT* (HeRD seed-0 Q-network) | {name} | {_stat(boxes, 2)} | - | {_stat(dist, 0)} | - | 1 | {len(eps)} |"
        )
    lines += [
        "",
        f"### The same {count} rooms per environment (eval seed 1, episodes 0-{count - 1}): boxes / distance (m)",
        "",
    ]
    lines += ["| policy | " + " | ".join(LAYOUTS.values()) + " |", "|---|" + "---|" * len(LAYOUTS)]
    reference = {layout: [r["layout_id"] for r in _episodes(HERD, "herd", layout, count)] for layout in LAYOUTS}
    for label, source, policy in PAIRED:
        if source != "sam" and not Path(source).exists():
            continue
        cells = []
        for layout in LAYOUTS:
            eps = _episodes(source, policy, layout, count)
            if [r["layout_id"] for r in eps] != reference[layout]:
                raise SystemExit(f"{label}: {layout} rooms differ from HeRD's")
            boxes, dist = [float(r["boxes"]) for r in eps], [float(r["distance"]) for r in eps]
            cells.append(f"{_stat(boxes, 1)} / {statistics.fmean(dist):.0f}")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    (HERE / "tables.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()

"""One Table I from several groups of runs, each row labelled by its group (the quick runs, the shipped ones).

herd.tables pools every run of one experiment into one row, and refuses two runs of one experiment and
training seed; a comparison of a quick SAM with the shipped SAM needs both as rows of their own. Each
group is therefore planned, evaluated and pooled as herd.tables does (same protocol, held results
reused, every group checked before any episode is played), and its rows take the group's method labels;
the paper's columns stay beside every row.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from herd.evaluation.paper_tables import (
    ENVIRONMENTS,
    TABLE1,
    RunPlan,
    csv_text,
    markdown,
    missing,
    plan_runs,
    plot_curves,
    pool,
    run_plans,
    runs_record,
    table_rows,
    write_atomic,
)

TITLE = "Table I: HeRD vs. baseline (SAM)"


@dataclass
class Group:
    """Runs whose rows share a kind (`quick`, `shipped`): their method labels and which checkpoint each gives."""

    name: str
    paths: Sequence[Path]
    labels: dict[str, str]  # experiment -> method cell
    which: str = "best"  # herd.tables' --which: `best`, else `last`
    curves: bool = False  # their training curves go to curves.png
    note: str = ""  # a footnote line under the table
    plans: list[RunPlan] = field(default_factory=list)


def evaluate_groups(
    groups: Sequence[Group],
    episodes: int,
    seed: int = 1,
    videos: int = 0,
    layouts: Sequence[str] = ENVIRONMENTS,
    progress: bool = True,
) -> list[str]:
    """Plan every group (raising TablesError before any episode), then play what is missing; returns notes."""
    notes: list[str] = []
    for group in groups:
        group.plans, found = plan_runs(group.paths, episodes, seed, group.which, videos, False, layouts)
        notes += found
    for note in notes:
        print(f"note: {note}", flush=True)
    run_plans([plan for group in groups for plan in group.plans], progress)
    return notes


def rows_of(groups: Sequence[Group], layouts: Sequence[str] = ENVIRONMENTS) -> list[dict[str, Any]]:
    """Table I's CSV rows, group after group, each method cell the group's label."""
    envs = [e for e in ENVIRONMENTS if e in layouts]
    rows = []
    for group in groups:
        for row in table_rows(pool(group.plans), TABLE1, envs):
            rows.append({**row, "method": group.labels.get(row["experiment"], row["method"])})
    return rows


def write_comparison(
    groups: Sequence[Group],
    out: Path,
    episodes: int,
    seed: int = 1,
    layouts: Sequence[str] = ENVIRONMENTS,
    notes: Sequence[str] = (),
) -> str:
    """table1.md / table1.csv (every group's rows), runs.json and curves.png in `out`; returns the Markdown."""
    out.mkdir(parents=True, exist_ok=True)
    envs = [e for e in ENVIRONMENTS if e in layouts]
    rows = rows_of(groups, layouts)
    absent = [f"{g.name}: {m}" for g in groups for m in missing(pool(g.plans), TABLE1, envs)]
    text = markdown(TITLE, rows, absent, episodes, seed)
    extra = [g.note for g in groups if g.note]
    if extra:
        text += "\n".join(extra) + "\n"
    write_atomic(out / "table1.md", text)
    write_atomic(out / "table1.csv", csv_text(rows))
    curved = [p for g in groups if g.curves for p in g.plans]
    curve_notes = plot_curves(curved, TABLE1, out / "curves.png") if curved else []
    plans = [p for g in groups for p in g.plans]
    evaluated = {id(p) for p in plans if p.evaluation is not None}
    record = runs_record(plans, episodes, seed, evaluated, [*notes, *curve_notes])
    record["groups"] = {g.name: [str(p.run_dir) for p in g.plans] for g in groups}
    write_atomic(out / "runs.json", json.dumps(record, indent=1) + "\n")
    for note in curve_notes:
        print(f"note: {note}", flush=True)
    return text

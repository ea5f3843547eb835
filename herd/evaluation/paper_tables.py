"""The paper's Table I (SAM vs HeRD) and Table II (ablations) from a set of runs, and the training curves.

    python -m herd.tables runs/sam/* runs/herd/* runs/no_diffusion/* --out results/tables

Each run's chosen checkpoint (`best`, else `last`) is evaluated with herd.evaluate's machinery into its
usual folder (`<run>/eval/best_step_XXXXXXXX/`); results already there are reused, as herd.train's final
evaluation reuses them, so a second invocation evaluates nothing. SAM runs are evaluated on their own
training layout, every other experiment on the paper's four environments (reference §12: 20 episodes
per environment, eval seed 1). Runs of one experiment (several training seeds) form one row: their
episodes are pooled for mean ± population std, as in the paper.
"""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from herd.evaluation.curves import plot_seed_curves
from herd.evaluation.task_metrics import TASK_COLUMNS as TASK_METRICS
from herd.io.checkpoint import Checkpointer, CheckpointError

PROG = "python -m herd.tables"
ENVIRONMENTS = ("small_empty", "small_columns", "large_columns", "large_divider")  # the paper's four
ENV_TITLES = {"small_empty": "SmallEmpty", "small_columns": "SmallColumns", "large_columns": "LargeColumns"}
ENV_TITLES["large_divider"] = "LargeDivider"
TABLE1 = ("sam", "herd")
TABLE2 = ("herd", "no_diffusion", "only_diffusion", "cumulative_progress", "no_step_penalty")
EXPERIMENTS = (*TABLE1, *TABLE2[1:])
LABELS = {
    "sam": "SAM (baseline)",
    "herd": "HeRD",
    "no_diffusion": "No diffusion policy",
    "only_diffusion": "Only diffusion policy",
    "cumulative_progress": "Cumulative progress reward",
    "no_step_penalty": "No step distance penalty",
}
PER_LAYOUT = ("sam",)  # trained per environment: evaluated on its own training layout only

# The paper's figures, transcribed from the paper (Caro and Smith, arXiv 2512.10099): Table I
# (\label{tab:baseline}, "Ours" and "Baseline") and Table II (\label{tab:ablation}); (boxes mean, boxes
# std, distance mean, distance std) over 20 episodes per environment. HeRD's row is the same in both tables.
PAPER: dict[str, dict[str, tuple[float, float, float, float]]] = {
    "herd": {
        "small_empty": (10.00, 0.00, 115, 23),
        "small_columns": (10.00, 0.00, 114, 31),
        "large_columns": (19.80, 0.51, 339, 67),
        "large_divider": (19.60, 0.92, 345, 69),
    },
    "sam": {
        "small_empty": (9.90, 0.30, 219, 76),
        "small_columns": (9.60, 0.80, 271, 110),
        "large_columns": (18.70, 3.08, 551, 206),
        "large_divider": (18.85, 1.39, 705, 212),
    },
    "no_diffusion": {
        "small_empty": (9.95, 0.22, 130, 38),
        "small_columns": (10.00, 0.00, 131, 25),
        "large_columns": (19.55, 0.86, 403, 136),
        "large_divider": (19.90, 0.44, 547, 138),
    },
    "only_diffusion": {
        "small_empty": (9.55, 0.50, 246, 79),
        "small_columns": (9.65, 0.48, 200, 90),
        "large_columns": (18.90, 1.22, 540, 186),
        "large_divider": (19.15, 0.85, 639, 141),
    },
    "cumulative_progress": {
        "small_empty": (10.00, 0.00, 150, 39),
        "small_columns": (9.80, 0.87, 138, 42),
        "large_columns": (18.75, 2.81, 435, 106),
        "large_divider": (18.90, 1.41, 408, 95),
    },
    "no_step_penalty": {
        "small_empty": (10.00, 0.00, 119, 25),
        "small_columns": (10.00, 0.00, 104, 26),
        "large_columns": (19.15, 3.26, 360, 77),
        "large_divider": (19.40, 1.24, 318, 58),
    },
}
CSV_FIELDS = (
    "experiment",
    "method",
    "environment",
    "boxes_mean",
    "boxes_std",
    "distance_mean",
    "distance_std",
    "seeds",
    "episodes",
    "training_seeds",
    "boxes_per_seed",
    "distance_per_seed",
    "paper_boxes_mean",
    "paper_boxes_std",
    "paper_distance_mean",
    "paper_distance_std",
    "odometry_mean",  # after the paper's columns: the CSV's earlier order stays
    "odometry_std",
    "odometry_per_seed",
)
TASK_FIELDS = tuple(f"{m}_{stat}" for m in TASK_METRICS for stat in ("mean", "std"))  # CSV, with task_metrics


class TablesError(ValueError):
    """Input the tables cannot be built from; the message is one line for the command's error."""


@dataclass
class RunPlan:
    """One run folder, the checkpoint evaluated and where its episodes are (or will be)."""

    run_dir: Path
    checkpoint: Path
    config: dict
    layouts: list[str]
    out_dir: Path
    note: str = ""
    evaluation: Any = None  # a herd.evaluation.plan.Evaluation when episodes must be played, None when reused
    rows: list[dict[str, Any]] = field(default_factory=list)

    @property
    def experiment(self) -> str:
        return str(self.config["name"])

    @property
    def seed(self) -> int:
        return int(self.config.get("seed", 0))

    @property
    def train_layout(self) -> str:
        return str(self.config["env"]["layout"])


def locate(path: str | Path, which: str = "best") -> tuple[Path, Path, str]:
    """(run folder, checkpoint folder, note) for a run folder, its checkpoints/ folder or a checkpoint folder.

    A run folder gives its `best` checkpoint (or `last` if `which` says so); without a best, `last`, with a note.
    """
    path = Path(path)
    if (path / "state.pt").is_file():  # a step_* or best folder given directly: exactly that one
        return path.parent.parent, path, ""
    run_dir = path.parent if path.name == "checkpoints" else path
    root = run_dir / "checkpoints"
    if not root.is_dir():
        raise TablesError(f"{path} is not a run folder or checkpoint (no checkpoints/ in it, no state.pt)")
    ckpt, note = Checkpointer(root), ""
    folder = ckpt.best() if which == "best" else None
    if folder is None:
        if which == "best":
            note = f"{run_dir}: no best checkpoint, using last"
        try:
            folder = ckpt.latest()
        except CheckpointError as err:
            raise TablesError(str(err)) from None
        if folder is None:
            raise TablesError(f"{run_dir} holds no checkpoint yet")
    return run_dir, folder, note


def layouts_for(config: dict, allowed: Sequence[str] = ENVIRONMENTS) -> list[str]:
    """SAM on its own training layout, every other experiment on each of the paper's environments allowed."""
    if str(config["name"]) in PER_LAYOUT:
        return [config["env"]["layout"]] if config["env"]["layout"] in allowed else []
    return [layout for layout in ENVIRONMENTS if layout in allowed]


def plan_runs(
    paths: Sequence[str | Path],
    episodes: int = 20,
    seed: int = 1,
    which: str = "best",
    videos: int = 0,
    overwrite: bool = False,
    allowed: Sequence[str] = ENVIRONMENTS,
) -> tuple[list[RunPlan], list[str]]:
    """Check every run and prepare every evaluation before any episode; (plans, notes). Raises TablesError."""
    from herd.evaluation.plan import default_out_dir, held_results, prepare

    plans: list[RunPlan] = []
    notes: list[str] = []
    seen: dict[Path, tuple[str, bool]] = {}
    identities: dict[tuple, Path] = {}
    for path in paths:
        run_dir, folder, note = locate(path, which)
        key, linked = run_dir.resolve(), Path(path).is_symlink()
        if key in seen and (linked or seen[key][1]):  # `runs/sam/*` also matches herd.train's `latest` link
            notes.append(f"{path} and {seen[key][0]} are one run (a link); counted once")
            continue
        if key in seen:
            raise TablesError(f"{path} is the run {seen[key][0]} again: each run may be given once")
        seen[key] = (str(path), linked)
        try:
            config = json.loads((folder / "config.json").read_text())
        except (OSError, json.JSONDecodeError) as err:
            raise TablesError(f"{folder}: no readable config.json, not a herd checkpoint ({err})") from None
        name = str(config.get("name"))
        if name not in EXPERIMENTS:
            raise TablesError(f"{run_dir} is experiment {name!r}, in neither table (expected one of {EXPERIMENTS})")
        plan = RunPlan(run_dir, folder, config, [], default_out_dir(folder, seed), note)
        identity = (plan.experiment, plan.seed, plan.train_layout if name in PER_LAYOUT else "")
        if identity in identities:
            raise TablesError(
                f"{run_dir} and {identities[identity]} are both {name} with training seed {plan.seed}"
                + (f" on {plan.train_layout}" if identity[2] else "")
                + ": the table would count one training seed twice"
            )
        identities[identity] = run_dir
        plan.layouts = layouts_for(config, allowed)
        if not plan.layouts:
            notes.append(f"{run_dir}: {name} trained on {plan.train_layout}, not among the layouts asked for; skipped")
            continue
        if note:
            notes.append(note)
        plans.append(plan)
    for plan in plans:  # every run found and distinct: now what each one needs, still before any episode
        if not overwrite and held_results(plan.out_dir) and (plan.out_dir / "summary.json").is_file():
            plan.rows = held_rows(plan, episodes, seed)  # reused as herd.train reuses them
            if videos and not videos_of(plan.out_dir):
                notes.append(f"{plan.out_dir}: results kept without GIFs (--overwrite evaluates again with --videos)")
        else:
            try:
                plan.evaluation = prepare(
                    plan.checkpoint,
                    plan.layouts,
                    episodes,
                    seed,
                    videos=videos,
                    overwrite=overwrite,
                    out_dir=plan.out_dir,
                )
            except (CheckpointError, ValueError, FileExistsError) as err:
                raise TablesError(" ".join(str(err).split())) from None
    return plans, notes


def _policy_label(config: dict) -> str:
    from herd.evaluation.plan import checkpoint_label
    from herd.policies.registry import policy_type_of

    return checkpoint_label(policy_type_of(config))


def read_rows(out_dir: Path, config: dict) -> list[dict[str, Any]]:
    """The checkpoint's own episodes in an eval folder's episodes.csv (baselines beside it left out)."""
    label = _policy_label(config)
    with open(out_dir / "episodes.csv", newline="") as f:
        return [row for row in csv.DictReader(f) if row["policy"] == label]


def held_rows(plan: RunPlan, episodes: int, seed: int) -> list[dict[str, Any]]:
    """The held episodes the tables need, checked to be exactly `episodes` per layout from seed `seed`'s stream.

    The eval seed is not stored beside the results, so it is checked through the rooms themselves: the
    layout digests of the first episodes of seed `seed`'s stream (env resets only, no episode is played).
    """
    rows = read_rows(plan.out_dir, plan.config)
    fix = "replace them with --overwrite"
    out = []
    for layout in plan.layouts:
        sel = sorted((r for r in rows if r["layout"] == layout), key=lambda r: int(r["episode"]))
        if not sel:
            raise TablesError(f"{plan.out_dir} holds no {layout} episodes; evaluate it with --overwrite")
        if len(sel) != episodes:
            raise TablesError(
                f"{plan.out_dir} holds {len(sel)} {layout} episodes, not the {episodes} asked for; {fix} "
                "or ask for that many with --episodes"
            )
        if [r["layout_id"] for r in sel] != stream_digests(plan.config, layout, episodes, seed):
            raise TablesError(
                f"{plan.out_dir} holds {layout} episodes of another eval seed than {seed}; "
                f"a table must not mix eval seeds: {fix} or pass that seed with --seed"
            )
        out += sel
    return out


def stream_digests(config: dict, layout: str, episodes: int, seed: int) -> list[str]:
    """The layout digests of the rooms run_episodes plays for (layout, episodes, seed): its resets, replayed."""
    from omegaconf import OmegaConf

    from herd.envs import make_env
    from herd.evaluation.episodes import layout_digest

    env = make_env(OmegaConf.create(config), layout=layout)
    env.set_seed(seed)
    env.reset()  # skipped by run_episodes as by the reference
    digests = []
    for _ in range(episodes):
        env.reset()
        digests.append(layout_digest(env.world.layout))
    env.close()
    return digests


def run_plans(plans: Sequence[RunPlan], progress: bool = True) -> None:
    """Play the evaluations still missing (one progress line per run, a tqdm bar per evaluation)."""
    for i, plan in enumerate(plans, 1):
        head = f"[{i}/{len(plans)}] {plan.experiment} seed {plan.seed} ({plan.run_dir}), {plan.checkpoint.name}"
        if plan.evaluation is None:
            print(f"{head}: kept from {plan.out_dir} (not evaluated again; --overwrite replaces it)", flush=True)
            continue
        print(f"{head}: evaluating on {', '.join(plan.layouts)} into {plan.out_dir}", flush=True)
        plan.evaluation.run(progress=progress)
        episodes = plan.evaluation.episodes
        plan.rows = [
            r
            for r in read_rows(plan.out_dir, plan.config)
            if r["layout"] in plan.layouts and int(r["episode"]) < episodes
        ]


def pool(plans: Sequence[RunPlan]) -> dict[str, dict[str, dict[str, Any]]]:
    """{experiment: {environment: stats}}: every seed's episodes pooled (mean, population std), per-seed means."""
    cells: dict[str, dict[str, list[tuple[int, list[dict]]]]] = {}
    for plan in plans:
        for layout in plan.layouts:
            rows = [r for r in plan.rows if r["layout"] == layout]
            cells.setdefault(plan.experiment, {}).setdefault(layout, []).append((plan.seed, rows))
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for experiment, layouts in cells.items():
        for layout, seeds in layouts.items():
            seeds.sort(key=lambda item: item[0])
            stats: dict[str, Any] = {
                "seeds": len(seeds),
                "episodes": sum(len(rows) for _, rows in seeds),
                "training_seeds": [s for s, _ in seeds],
            }
            for metric in ("boxes", "distance"):
                values = np.array([float(r[metric]) for _, rows in seeds for r in rows])
                stats[f"{metric}_mean"], stats[f"{metric}_std"] = float(values.mean()), float(values.std())
                stats[f"{metric}_per_seed"] = [float(np.mean([float(r[metric]) for r in rows])) for _, rows in seeds]
            for metric in ("odometry", *TASK_METRICS):  # episodes evaluated before a column existed lack it
                values = _column([r for _, rows in seeds for r in rows], metric)
                if values is not None:
                    stats[f"{metric}_mean"], stats[f"{metric}_std"] = float(values.mean()), float(values.std())
            per_seed = [_column(rows, "odometry") for _, rows in seeds]
            if all(v is not None for v in per_seed):
                stats["odometry_per_seed"] = [float(v.mean()) for v in per_seed]
            out.setdefault(experiment, {})[layout] = stats
    return out


def _column(rows: Sequence[dict], metric: str) -> np.ndarray | None:
    """The metric of every row as floats, or None when a row lacks it (held from an older evaluation)."""
    if not rows or any(r.get(metric) in (None, "") for r in rows):
        return None
    return np.array([float(r[metric]) for r in rows])


def table_rows(
    pooled: dict,
    experiments: Sequence[str],
    environments: Sequence[str] = ENVIRONMENTS,
    task_metrics: bool = False,
) -> list[dict]:
    """The CSV rows of one table, in the paper's order; a cell without runs is left out.

    `task_metrics` adds Bench-Push's success rate, efficiency and effort (None where a run's held
    episodes predate them)."""
    rows = []
    for experiment in experiments:
        for env in environments:
            s = pooled.get(experiment, {}).get(env)
            if s is None:
                continue
            paper = PAPER[experiment][env]
            rows.append(
                {
                    "experiment": experiment,
                    "method": LABELS[experiment],
                    "environment": ENV_TITLES[env],
                    **{k: s[k] for k in ("boxes_mean", "boxes_std", "distance_mean", "distance_std")},
                    "seeds": s["seeds"],
                    "episodes": s["episodes"],
                    "training_seeds": ";".join(map(str, s["training_seeds"])),
                    "boxes_per_seed": ";".join(f"{v:.4f}" for v in s["boxes_per_seed"]),
                    "distance_per_seed": ";".join(f"{v:.4f}" for v in s["distance_per_seed"]),
                    "paper_boxes_mean": paper[0],
                    "paper_boxes_std": paper[1],
                    "paper_distance_mean": paper[2],
                    "paper_distance_std": paper[3],
                    "odometry_mean": s.get("odometry_mean"),
                    "odometry_std": s.get("odometry_std"),
                    "odometry_per_seed": ";".join(f"{v:.4f}" for v in s.get("odometry_per_seed", [])),
                    **({k: s.get(k) for k in TASK_FIELDS} if task_metrics else {}),
                }
            )
    return rows


def missing(pooled: dict, experiments: Sequence[str], environments: Sequence[str] = ENVIRONMENTS) -> list[str]:
    """`method (environments)` for every cell of a table that no run gave."""
    out = []
    for experiment in experiments:
        absent = [ENV_TITLES[e] for e in environments if e not in pooled.get(experiment, {})]
        if absent:
            out.append(
                f"{LABELS[experiment]} ({', '.join(absent)})" if len(absent) < len(environments) else LABELS[experiment]
            )
    return out


def markdown(
    title: str, rows: Sequence[dict], absent: Sequence[str], episodes: int, seed: int, task_metrics: bool = False
) -> str:
    """One table in Markdown: ours beside the paper's, a footnote with the protocol and what was not given.

    `task_metrics` adds the columns success rate, efficiency and effort (Bench-Push's; not in the paper)."""
    head = "| method | environment | boxes | paper boxes | distance (m) | paper distance | odometry (m) | seeds "
    head += "| episodes |"
    extra = " success rate | efficiency | effort |" if task_metrics else ""
    lines = [f"### {title}", "", head + extra, "|---" * (9 + 3 * task_metrics) + "|"]
    for r in rows:
        task = "".join(f" {_mean_std(r.get(f'{m}_mean'), r.get(f'{m}_std'))} |" for m in TASK_METRICS)
        lines.append(
            f"| {r['method']} | {r['environment']} | {r['boxes_mean']:.2f} ± {r['boxes_std']:.2f} "
            f"| {r['paper_boxes_mean']:.2f} ± {r['paper_boxes_std']:.2f} "
            f"| {r['distance_mean']:.0f} ± {r['distance_std']:.0f} "
            f"| {r['paper_distance_mean']:.0f} ± {r['paper_distance_std']:.0f} "
            f"| {_mean_std(r.get('odometry_mean'), r.get('odometry_std'), 0)} | {r['seeds']} | {r['episodes']} |"
            + (task if task_metrics else "")
        )
    if not rows:
        lines.append("| (no runs given) | | | | | | | | |" + " |" * (3 * task_metrics))
    lines += [
        "",
        f"Mean ± population std over the episodes of every training seed pooled ({episodes} per environment and "
        f"seed, eval seed {seed}); paper: Caro and Smith, arXiv 2512.10099, Tables I and II, 20 episodes, "
        "one training run.",
        "Distance: the reference's chord sum (per step, from each planned waypoint to where the robot stopped), "
        "what the paper reports; odometry: the integrated length of the path the robot drove (not in the paper; "
        "`-`: episodes evaluated before it was recorded).",
    ]
    if task_metrics:
        lines.append(
            "Success rate, efficiency and effort: Bench-Push's task-driven metrics per episode (fraction of boxes "
            "delivered; minimum spanning tree over the robot start, delivered boxes and their nearest receptacle "
            "points over odometry; needed over spent mass-distance), not reported by the paper; `-`: episodes "
            "evaluated before they existed."
        )
    if absent:
        lines.append(f"Not given (no runs): {'; '.join(absent)}.")
    return "\n".join(lines) + "\n"


def _mean_std(mean: float | None, std: float | None, digits: int = 2) -> str:
    return "-" if mean is None or std is None else f"{mean:.{digits}f} ± {std:.{digits}f}"


def csv_text(rows: Sequence[dict], task_metrics: bool = False) -> str:
    buf = io.StringIO()
    fields = [*CSV_FIELDS, *(TASK_FIELDS if task_metrics else ())]
    writer = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


def write_atomic(path: Path, text: str) -> None:
    """Write beside, then rename over: a kill leaves the previous file or the new one, never half of one."""
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def plot_curves(plans: Sequence[RunPlan], experiments: Sequence[str], out: Path, points: int = 200) -> list[str]:
    """curves.png: per experiment the mean over its seeds with a band (herd.evaluation.curves: the periodic
    greedy evaluation where every run logged it, else the training episodes after the warm-up). Returns
    notes; writes nothing without logs."""
    notes, series = [], {}
    for experiment in experiments:
        given = [p.run_dir for p in plans if p.experiment == experiment]
        if given:
            series[LABELS[experiment]] = given
        else:
            notes.append(f"curves: no {experiment} runs given")
    written, curve_notes = plot_seed_curves(series, out, points) if series else (None, [])
    notes += curve_notes
    if written is None:
        notes.append("curves.png not written: no training logs for " + ", ".join(experiments))
    return notes


def videos_of(out_dir: Path) -> list[str]:
    return sorted(str(p) for p in (out_dir / "videos").glob("*.gif"))


def runs_record(
    plans: Sequence[RunPlan], episodes: int, seed: int, evaluated: set[int], notes: Sequence[str] = ()
) -> dict[str, Any]:
    """runs.json: what each number came from (run, checkpoint, eval folder, protocol) and what was skipped."""
    return {
        "eval_seed": seed,
        "episodes": episodes,
        "notes": list(notes),
        "runs": [
            {
                "run": str(p.run_dir),
                "experiment": p.experiment,
                "training_seed": p.seed,
                "training_layout": p.train_layout,
                "policy_type": (p.config.get("policy") or {}).get("type", "spatial_q"),
                "checkpoint": str(p.checkpoint),
                "eval_dir": str(p.out_dir),
                "layouts": p.layouts,
                "eval_seed": seed,
                "episodes": episodes,
                "evaluated_now": id(p) in evaluated,
                "videos": videos_of(p.out_dir),
            }
            for p in plans
        ],
    }


def make_tables(
    paths: Sequence[str | Path],
    out: Path,
    episodes: int = 20,
    seed: int = 1,
    which: str = "best",
    videos: int = 0,
    overwrite: bool = False,
    layouts: Sequence[str] = ENVIRONMENTS,
    curves: Sequence[str] = ("herd", "no_diffusion"),
    progress: bool = True,
    tables: Sequence[str] = ("table1", "table2"),
    task_metrics: bool = False,
) -> dict[str, Any]:
    """Evaluate what is missing, write the tables, runs.json and curves.png to `out`; returns the pooled stats.

    `tables` picks which of the two are written and printed (the quick start has only Table I's rows);
    `task_metrics` adds Bench-Push's success rate, efficiency and effort as columns (default: the paper's)."""
    plans, notes = plan_runs(paths, episodes, seed, which, videos, overwrite, layouts)
    for note in notes:
        print(f"note: {note}", flush=True)
    evaluated = {id(p) for p in plans if p.evaluation is not None}
    run_plans(plans, progress)
    pooled = pool(plans)
    out.mkdir(parents=True, exist_ok=True)
    envs = [e for e in ENVIRONMENTS if e in layouts]
    texts = []
    for stem, title, experiments in (
        ("table1", "Table I: HeRD vs. baseline (SAM)", TABLE1),
        ("table2", "Table II: effect of the components of HeRD", TABLE2),
    ):
        if stem not in tables:
            continue
        rows = table_rows(pooled, experiments, envs, task_metrics)
        text = markdown(title, rows, missing(pooled, experiments, envs), episodes, seed, task_metrics)
        write_atomic(out / f"{stem}.csv", csv_text(rows, task_metrics))
        write_atomic(out / f"{stem}.md", text)
        texts.append(text)
    curve_notes = plot_curves(plans, curves, out / "curves.png") if curves else []
    record = runs_record(plans, episodes, seed, evaluated, [*notes, *curve_notes])
    write_atomic(out / "runs.json", json.dumps(record, indent=1) + "\n")
    for note in curve_notes:
        print(f"note: {note}", flush=True)
    print("\n" + "\n".join(texts))
    written = [f"{s}.{x}" for s in ("table1", "table2") if s in tables for x in ("md", "csv")] + ["runs.json"]
    if (out / "curves.png").is_file() and not any(n.startswith("curves.png not") for n in curve_notes):
        written.append("curves.png")
    print(f"written to {out}: {', '.join(written)}")
    return pooled

"""Slow schedule or a difference that does not go away? HeRD's periodic evaluations over the 60k schedule
beside the shorter runs of issue 20, and how often its training goals fall inside the arrival radius.

    python experiments/tables_60k/schedule.py [--run herd_60k=RUN_DIR ...]  # -> schedule.md, schedule.png

The periodic evaluation is the mean boxes over the paper's four rooms, 5 greedy episodes each on the
held-out stream seed 1000 (the same rooms for every run). In the figure each row is the mean over its
seeds with their min-max band; colour is the method, line style the schedule, the legends below the
panels. The near-goal fraction is the share of a training episode's steps whose goal pixel lies within
the controller's 0.6 m arrival radius (the turn in place of the stalling trap, experiments/herd_learning),
averaged over the episodes ending in each bin.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from herd.evaluation.curves import (
    eval_every,
    evaluation_curve,
    palette,
    read_scalar,
    save_atomic,
    seed_count,
    warmup_of,
)

HERE = Path(__file__).resolve().parent
EXPERIMENTS = HERE.parent
PAPER_HERD_MEAN = (10.00 + 10.00 + 19.80 + 19.60) / 4  # Table I's HeRD row, mean over the four rooms
ROWS_60K = {"herd": "HeRD", "cumulative_progress": "cumulative progress", "no_diffusion": "no diffusion"}
ROWS_60K |= {"only_diffusion": "only diffusion", "no_step_penalty": "no step penalty"}  # trained on large_mixed


def seeds_label(label: str, runs: list[Path], prefix: str) -> str:
    """ "LABEL (seed 0)" or "LABEL (seeds 0, 1)", the seeds read from the run folders' names after `prefix`."""
    seeds = ", ".join(r.name.removeprefix(prefix) for r in runs)
    return f"{label} (seed{'s' if len(runs) > 1 else ''} {seeds})"


def shipped_60k() -> dict[str, list[Path]]:
    """Label -> the lite-60k seeds of each row shipped so far (SAM's periodic evaluation is of its one room,
    not the four rooms' mean, so it is not drawn here)."""
    out = {}
    for name, label in ROWS_60K.items():
        runs = sorted(HERE.glob(f"runs/{name}_seed*"))
        if runs:
            out[seeds_label(f"{label} lite-60k, overlap", runs, f"{name}_seed")] = runs
    return out


RUNS = {  # label -> shipped run folders (logs/ as herd.train writes them)
    **shipped_60k(),
    "HeRD lite-20k, sync (seeds 0, 1)": [EXPERIMENTS / f"tables_lite/runs/herd_seed{s}" for s in (0, 1)],
    "cumulative progress lite-20k (seed 0)": [EXPERIMENTS / "tables_lite/runs/cumulative_progress_seed0"],
    "only diffusion lite-20k (seed 0)": [EXPERIMENTS / "tables_lite/runs/only_diffusion_seed0"],
    "no step penalty lite-20k (seed 0)": [EXPERIMENTS / "tables_lite/runs/no_step_penalty_seed0"],
    "no diffusion lite-20k (seed 0)": [EXPERIMENTS / "tables_lite/runs/no_diffusion_seed0"],
    "stall penalty lite-10k (seeds 0, 1)": [
        EXPERIMENTS / f"herd_learning/runs/herd_stall_penalty_seed{s}" for s in (0, 1)
    ],
    "small_mixed lite-10k (seeds 0, 1)": [EXPERIMENTS / f"herd_learning/runs/herd_small_mixed_seed{s}" for s in (0, 1)],
}
SIDE_60K = {  # label -> (experiment folder, run prefix) of the lite-60k HeRD variants shipped beside the rows
    "HeRD trained in small_mixed, lite-60k": ("training_room_60k", "small_mixed_seed"),
    "HeRD with the wide Q-network (32/64/64), lite-60k": ("qnet_width_60k", "wide_seed"),
}
for side_label, (side_folder, side_prefix) in SIDE_60K.items():
    side_runs = sorted((EXPERIMENTS / side_folder / "runs").glob(f"{side_prefix}*"))
    if side_runs:
        RUNS[seeds_label(side_label, side_runs, side_prefix)] = side_runs
# the figure: colour = method (the first of these words a label starts with), line style = schedule
METHODS = ("HeRD trained in small_mixed", "HeRD with the wide", *ROWS_60K.values(), "stall penalty", "small_mixed")
SCHEDULES = {"lite-60k": "-", "lite-20k": "--", "lite-10k": ":"}


def method_of(label: str) -> str:
    """The method a row's label names (HeRD's variants in small_mixed count as one); a label given with
    --run that names none is a method of its own."""
    for method in METHODS:
        if label.lower().startswith(method.lower()):
            return "small_mixed" if "small_mixed" in method else method
    return label


def style_of(label: str) -> str:
    """The line style of the schedule a label names; solid for a label that names none."""
    return next((style for name, style in SCHEDULES.items() if name in label), "-")


BIN = 5000  # env steps per near-goal bin


def near_goal_by_bin(run: Path) -> dict[int, float]:
    """Bin end (env steps) -> mean near-goal fraction of the training episodes ending in that bin; {} for
    runs older than the diagnostic (the lite-20k runs)."""
    if not sorted(run.glob("logs/*/scalars/train/episode_near_goal_steps.csv")):
        return {}
    steps, near = read_scalar(run, "train/episode_near_goal_steps")
    _, length = read_scalar(run, "train/episode_steps")
    bins: dict[int, list[float]] = {}
    for s, n, k in zip(steps, near, length, strict=True):
        bins.setdefault(int(np.ceil(s / BIN) * BIN), []).append(n / max(k, 1.0))
    return {b: float(np.mean(v)) for b, v in sorted(bins.items())}


def draw(runs: dict[str, list[Path]], near: dict[str, list[dict[int, float]]]):
    """The figure: per row the periodic evaluation's mean over its seeds with their min-max band (left) and
    the near-goal share likewise (right, the rows that logged it); each panel's legend below it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    methods = list(dict.fromkeys(method_of(label) for label in runs))
    colour = dict(zip(methods, palette(len(methods)), strict=True))
    fig, (ax_val, ax_near) = plt.subplots(1, 2, figsize=(12, 4.2))
    warmups = set()
    for label, folders in runs.items():
        style = {"color": colour[method_of(label)], "ls": style_of(label), "lw": 1.3, "ms": 3, "marker": "o"}
        curves = {ax_val: evaluation_curve([read_scalar(r, "val/boxes") for r in folders], eval_every(folders))}
        ax_val.plot(curves[ax_val].steps, curves[ax_val].mean, label=label, **style)
        logged = [bins for bins in near[label] if bins]
        if logged:
            curves[ax_near] = evaluation_curve([(np.array(list(b)), np.array(list(b.values()))) for b in logged], BIN)
            seeds = seed_count(curves[ax_near].seeds)
            ax_near.plot(
                curves[ax_near].steps, curves[ax_near].mean, label=f"{label.rsplit(' (', 1)[0]} ({seeds})", **style
            )
        for ax, curve in curves.items():
            if curve.seeds > 1:
                ax.fill_between(curve.steps, *curve.band("min-max"), color=style["color"], alpha=0.12, lw=0)
        warmups |= {w.steps for w in map(warmup_of, folders) if w is not None}
    ax_val.axhline(PAPER_HERD_MEAN, color="k", ls="-.", lw=1, label=f"paper's HeRD ({PAPER_HERD_MEAN:.2f})")
    ax_val.set_ylabel("boxes, periodic evaluation")
    ax_near.set_ylabel("steps aimed inside the arrival radius")
    for ax in (ax_val, ax_near):
        for steps in sorted(warmups):
            ax.axvline(steps, color="0.5", ls=":", lw=1)
        handles, _ = ax.get_legend_handles_labels()
        ends = ", ".join(f"{s:,}" for s in sorted(warmups))
        handles.append(Line2D([], [], color="0.5", ls=":", lw=1, label=f"end of the uniform warm-up ({ends} steps)"))
        ax.set_xlabel("env steps (warm-up included)")
        ax.grid(alpha=0.3)
        ax.legend(
            handles=handles,
            fontsize=6.5,
            ncol=2,
            loc="upper center",
            bbox_to_anchor=(0.5, -0.16),
            title="mean over seeds, band: their min-max; colour: method, line: schedule",
            title_fontsize=6.5,
        )
    ax_val.set_title("periodic greedy evaluation (4 rooms x 5 episodes, held-out seed 1000)", fontsize=9)
    ax_near.set_title("near-goal share of training steps, per 5k-step bin (rows that logged it)", fontsize=9)
    return fig


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--run", action="append", default=[], help="LABEL=RUN_DIR, replacing or adding a row")
    parser.add_argument("--out", type=Path, default=HERE)
    args = parser.parse_args(argv)
    runs = dict(RUNS)
    for pair in args.run:
        label, _, folder = pair.partition("=")
        if not label or not Path(folder).is_dir():
            parser.error(f"--run {pair!r}: give LABEL=RUN_DIR with an existing run folder")
        runs[label] = [Path(folder)]
    lines = [
        "| run | seed folder | periodic evaluation: step -> boxes (mean of 4 rooms x 5 episodes) |",
        "|---|---|---|",
    ]
    near_lines = [
        "| run | seed folder | near-goal fraction of training steps, per 5k-step bin of episode ends |",
        "|---|---|---|",
    ]
    near: dict[str, list[dict[int, float]]] = {}
    for label, folders in runs.items():
        for run in folders:
            steps, boxes = read_scalar(run, "val/boxes")
            evals = ", ".join(f"{int(s)}: {b:.2f}" for s, b in zip(steps, boxes, strict=True))
            lines.append(f"| {label} | `{run.name}` | {evals} |")
            bins = near_goal_by_bin(run)
            near.setdefault(label, []).append(bins)
            cells = ", ".join(f"{b - BIN}-{b}: {f:.3f}" for b, f in bins.items()) or "not logged (older than it)"
            near_lines.append(f"| {label} | `{run.name}` | {cells} |")
    fig = draw(runs, near)
    save_atomic(fig, args.out / "schedule.png", dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)
    text = "\n".join(
        ["# HeRD over the schedule (`python experiments/tables_60k/schedule.py`)", "", *lines, "", *near_lines, ""]
    )
    (args.out / "schedule.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()

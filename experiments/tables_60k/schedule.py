"""Slow schedule or a difference that does not go away? HeRD's periodic evaluations over the 60k schedule
beside the shorter runs of issue 20, and how often its training goals fall inside the arrival radius.

    python experiments/tables_60k/schedule.py [--run herd_60k=RUN_DIR ...]  # -> schedule.md, schedule.png

The periodic evaluation is the mean boxes over the paper's four rooms, 5 greedy episodes each on the
held-out stream seed 1000 (the same rooms for every run). The near-goal fraction is the share of a
training episode's steps whose goal pixel lies within the controller's 0.6 m arrival radius (the turn in
place of the stalling trap, experiments/herd_learning), averaged over the episodes ending in each bin.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from herd.evaluation.curves import read_scalar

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


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--run", action="append", default=[], help="LABEL=RUN_DIR, replacing or adding a row")
    parser.add_argument("--out", type=Path, default=HERE)
    args = parser.parse_args(argv)
    runs = dict(RUNS)
    for pair in args.run:
        label, _, folder = pair.partition("=")
        runs[label] = [Path(folder)]
    lines = [
        "| run | seed folder | periodic evaluation: step -> boxes (mean of 4 rooms x 5 episodes) |",
        "|---|---|---|",
    ]
    near_lines = [
        "| run | seed folder | near-goal fraction of training steps, per 5k-step bin of episode ends |",
        "|---|---|---|",
    ]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_val, ax_near) = plt.subplots(1, 2, figsize=(11, 4.2))
    for i, (label, folders) in enumerate(runs.items()):
        color = f"C{i}"
        for j, run in enumerate(folders):
            steps, boxes = read_scalar(run, "val/boxes")
            evals = ", ".join(f"{int(s)}: {b:.2f}" for s, b in zip(steps, boxes, strict=True))
            lines.append(f"| {label} | `{run.name}` | {evals} |")
            ax_val.plot(steps, boxes, "o-", color=color, ms=3, lw=1.2, label=label if j == 0 else None)
            near = near_goal_by_bin(run)
            cells = ", ".join(f"{b - BIN}-{b}: {f:.3f}" for b, f in near.items()) or "not logged (older than it)"
            near_lines.append(f"| {label} | `{run.name}` | {cells} |")
            ax_near.plot(list(near), list(near.values()), "o-", color=color, ms=3, lw=1.2)
    ax_val.axhline(PAPER_HERD_MEAN, color="k", ls=":", lw=1, label=f"paper's HeRD ({PAPER_HERD_MEAN:.2f})")
    ax_val.set_ylabel("boxes, periodic evaluation")
    ax_near.set_ylabel("steps aimed inside the arrival radius")
    for ax in (ax_val, ax_near):
        ax.set_xlabel("env steps (1,000 warm-up included)")
        ax.grid(alpha=0.3)
    ax_val.legend(fontsize=6.5, loc="lower right")
    fig.tight_layout()
    args.out.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out / "schedule.png", dpi=110)
    plt.close(fig)
    text = "\n".join(
        ["# HeRD over the schedule (`python experiments/tables_60k/schedule.py`)", "", *lines, "", *near_lines, ""]
    )
    (args.out / "schedule.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()

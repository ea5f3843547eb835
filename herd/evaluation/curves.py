"""Learning curves from a run's CSV logs (TorchRL CSVLogger): boxes, distance and reward per episode.

python -m herd.evaluation.curves runs/sam/env-small_empty__experiment-sam --out curve.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

PANELS = (
    ("train/episode_boxes", "boxes per episode"),
    ("train/episode_distance", "robot distance per episode (m)"),
    ("train/episode_reward", "reward per episode"),
    ("train/epsilon", "epsilon"),
)


def read_scalar(run_dir: Path, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(steps, values) of one logged scalar; the CSV logger writes <logs>/<exp>/scalars/<name>.csv."""
    files = sorted(Path(run_dir, "logs").glob(f"*/scalars/{name}.csv"))
    if not files:
        raise FileNotFoundError(f"no CSV log for {name!r} under {run_dir}/logs (was logger=csv?)")
    data = np.loadtxt(files[0], delimiter=",", ndmin=2)
    return data[:, 0], data[:, 1]


def plot_learning_curve(run_dir: str | Path, out: str | Path, title: str | None = None) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(PANELS), figsize=(4 * len(PANELS), 3.2))
    for ax, (name, label) in zip(axes, PANELS, strict=True):
        steps, values = read_scalar(Path(run_dir), name)
        ax.plot(steps, values, lw=1.2, label="training (last 20 episodes, epsilon-greedy)")
        if name == "train/episode_boxes" and sorted(Path(run_dir, "logs").glob("*/scalars/val/boxes.csv")):
            val_steps, val = read_scalar(Path(run_dir), "val/boxes")
            ax.plot(val_steps, val, "o--", lw=1.2, ms=3, label="periodic greedy evaluation (held-out seeds)")
            ax.legend(fontsize=7, loc="lower right")
        ax.set_xlabel("env steps")
        ax.set_title(label, fontsize=10)
        ax.grid(alpha=0.3)
    fig.suptitle(title or Path(run_dir).name, fontsize=10)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def plot_mean_curves(curves: dict[str, tuple[np.ndarray, np.ndarray]], out: Path, ylabel: str) -> Path:
    """One line per label: the mean of its [seeds, steps] values on its step grid, a min-max band around it.

    Written atomically (a temporary file, then os.replace), so a kill never leaves half a PNG.
    """
    import os

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.6))
    for label, (grid, values) in curves.items():
        (line,) = ax.plot(grid, values.mean(0), lw=1.4, label=label)
        ax.fill_between(grid, values.min(0), values.max(0), color=line.get_color(), alpha=0.2, lw=0)
    ax.set_xlabel("env steps")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    tmp = out.with_name(f".{out.name}.tmp")
    fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
    os.replace(tmp, out)
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--out", type=Path, default=None, help="PNG path (default: <run>/learning_curve.png)")
    parser.add_argument("--title", default=None)
    args = parser.parse_args(argv)
    print(plot_learning_curve(args.run_dir, args.out or args.run_dir / "learning_curve.png", args.title))


if __name__ == "__main__":
    main()

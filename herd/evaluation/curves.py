"""Learning curves from runs' CSV logs (TorchRL CSVLogger): one run's panels, or a band over training seeds.

python -m herd.evaluation.curves runs/sam/env-small_empty__experiment-sam --out curve.png

The seed curves draw the periodic greedy evaluation (`val/boxes`, run.eval_every) where every run logged
it: boxes per training episode mix the warm-up's random actions and epsilon-greedy play, so a curve of
them can fall while the policy improves. Runs without periodic evaluations fall back to the training
episodes, the points inside the warm-up set apart as a marker of their own. Each run's warm-up end is a
dotted line, the legend stands outside the data, and every series has its own colour.
"""

from __future__ import annotations

import argparse
import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

PANELS = (
    ("train/episode_boxes", "boxes per episode"),
    ("train/episode_distance", "robot distance per episode (m)"),
    ("train/episode_reward", "reward per episode"),
    ("train/epsilon", "epsilon"),
)
EVALUATION, TRAINING = "val/boxes", "train/episode_boxes"
MAX_MIN_MAX_SEEDS = 3  # up to this many seeds a band is their min-max; beyond it, mean ± standard error


def read_scalar(run_dir: Path, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(steps, values) of one logged scalar; the CSV logger writes <logs>/<exp>/scalars/<name>.csv."""
    files = sorted(Path(run_dir, "logs").glob(f"*/scalars/{name}.csv"))
    if not files:
        raise FileNotFoundError(f"no CSV log for {name!r} under {run_dir}/logs (was logger=csv?)")
    data = np.loadtxt(files[0], delimiter=",", ndmin=2)
    return data[:, 0], data[:, 1]


def has_scalar(run_dir: Path, name: str) -> bool:
    return bool(sorted(Path(run_dir, "logs").glob(f"*/scalars/{name}.csv")))


def palette(n: int) -> list[tuple[float, float, float]]:
    """`n` distinct RGB colours: matplotlib's tab10 up to 10, tab20 (dark shades first) up to 20, then
    evenly spaced hues; a colour cycle of 10 repeats from the 11th series."""
    from matplotlib import colormaps

    if n <= 10:
        return [colormaps["tab10"](i)[:3] for i in range(n)]
    if n <= 20:
        order = [*range(0, 20, 2), *range(1, 20, 2)]
        return [colormaps["tab20"](i)[:3] for i in order[:n]]
    return [colormaps["hsv"](i / n)[:3] for i in range(n)]


def seed_count(n: int) -> str:
    """'1 seed', '2 seeds': a legend says how many training runs each line pools."""
    return f"{n} seed" if n == 1 else f"{n} seeds"


@dataclass(frozen=True)
class Warmup:
    """The env steps before learning starts (trainer.learning_starts) and how they act (trainer.warmup)."""

    steps: int
    kind: str  # "uniform": random actions; "policy": the initial network's epsilon-greedy actions

    @property
    def text(self) -> str:
        return "uniform random actions" if self.kind == "uniform" else "initial policy, no updates"


def run_config(run_dir: Path) -> dict[str, Any] | None:
    """The resolved config a checkpoint of the run saved (best, else the newest step), None without one."""
    for folder in sorted(Path(run_dir, "checkpoints").glob("*/config.json"), reverse=True):
        try:
            return json.loads(folder.read_text())
        except (OSError, ValueError):
            continue
    return None


def warmup_of(run_dir: Path) -> Warmup | None:
    config = run_config(run_dir)
    trainer = (config or {}).get("trainer") or {}
    if "learning_starts" not in trainer:
        return None
    return Warmup(int(trainer["learning_starts"]), str(trainer.get("warmup", "uniform")))


@dataclass(frozen=True)
class SeedCurve:
    """One series over its training seeds: the mean, a band and the seed count at every step."""

    steps: np.ndarray
    values: np.ndarray  # [seeds, steps]; nan where a seed has no point (a run cut short)

    @property
    def seeds(self) -> int:
        return len(self.values)

    @property
    def mean(self) -> np.ndarray:
        return np.nanmean(self.values, axis=0)

    @property
    def counts(self) -> np.ndarray:
        return np.isfinite(self.values).sum(axis=0)

    def band(self, kind: str) -> tuple[np.ndarray, np.ndarray]:
        """(low, high): the seeds' min-max, or the mean ± standard error; the mean itself where one seed."""
        if kind == "min-max":
            return np.nanmin(self.values, axis=0), np.nanmax(self.values, axis=0)
        n, mean = self.counts, self.mean
        squares = np.nansum((self.values - mean) ** 2, axis=0)
        se = np.where(n > 1, np.sqrt(squares / np.maximum(n - 1, 1) / np.maximum(n, 1)), 0.0)
        return mean - se, mean + se


def evaluation_curve(logs: Sequence[tuple[np.ndarray, np.ndarray]], every: int | None) -> SeedCurve:
    """Periodic evaluations lined up across seeds: each runs at the first episode end after a multiple of
    `every`, so it belongs to that multiple (or, with `every` unknown, to its place in the run's order)."""
    keyed = []
    for steps, values in logs:
        keys = (steps // every * every).astype(int) if every else np.arange(len(steps))
        keyed.append(dict(zip(keys.tolist(), values.tolist(), strict=True)))
    keys = sorted(set().union(*keyed))
    values = np.array([[k.get(key, np.nan) for key in keys] for k in keyed])
    if every:
        return SeedCurve(np.array(keys, dtype=float), values)
    mean_steps = [np.mean([s[i] for s, _ in logs if i < len(s)]) for i in keys]
    return SeedCurve(np.array(mean_steps), values)


def training_curve(logs: Sequence[tuple[np.ndarray, np.ndarray]], points: int = 200) -> SeedCurve:
    """Training logs on a common step grid where every seed has logged (linear interpolation)."""
    lo, hi = max(float(s.min()) for s, _ in logs), min(float(s.max()) for s, _ in logs)
    grid = np.linspace(lo, hi, points) if hi > lo else np.array([lo])
    return SeedCurve(grid, np.stack([np.interp(grid, s, v) for s, v in logs]))


def eval_every(runs: Sequence[Path]) -> int | None:
    """The runs' common run.eval_every, None where a config is missing or they differ."""
    found = {int(((run_config(r) or {}).get("run") or {}).get("eval_every", 0) or 0) for r in runs}
    return found.pop() if len(found) == 1 and 0 not in found else None


def _logged(run: Path, name: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(steps, values) of a scalar the run logged at least once, else None."""
    if not has_scalar(run, name):
        return None
    try:
        steps, values = read_scalar(run, name)
    except (ValueError, IndexError):  # an empty or cut CSV
        return None
    return (steps, values) if len(steps) else None


def plot_seed_curves(series: dict[str, Sequence[Path]], out: Path, points: int = 200) -> tuple[Path | None, list[str]]:
    """Draw every series (label -> its training seeds' run folders) into `out`; returns (the PNG, or None
    where no run logged anything, and notes). Periodic evaluations where every run logged them, else
    training episodes (see the module docstring).

    Written atomically (a temporary file, then os.replace), so a kill never leaves half a PNG."""
    runs_of = {label: [Path(r) for r in runs] for label, runs in series.items()}
    evaluated = all(_logged(r, EVALUATION) is not None for runs in runs_of.values() for r in runs)
    name = EVALUATION if evaluated else TRAINING
    notes = [] if evaluated else [f"curves: training episodes drawn (not every run logged {EVALUATION})"]
    curves: dict[str, SeedCurve] = {}
    warmups: dict[str, tuple[Warmup | None, float | None]] = {}
    for label, runs in runs_of.items():
        logs = []
        for run in runs:
            logged = _logged(run, name)
            if logged is None:
                notes.append(f"curves: {run} left out (no {name} logged)")
            else:
                logs.append(logged)
        warm = max((w for w in map(warmup_of, runs) if w is not None), key=lambda w: w.steps, default=None)
        level = None
        if not evaluated and warm is not None and logs:  # the warm-up's episodes: a marker, not the curve
            inside = [v[s <= warm.steps] for s, v in logs]
            level = float(np.mean([v[-1] for v in inside if len(v)])) if any(len(v) for v in inside) else None
            logs = [(s[s > warm.steps], v[s > warm.steps]) for s, v in logs if (s > warm.steps).any()]
        if not logs:
            notes.append(f"curves: {label} left out (no {name} logged{'' if evaluated else ' after the warm-up'})")
            continue
        curves[label] = evaluation_curve(logs, eval_every(runs)) if evaluated else training_curve(logs, points)
        warmups[label] = (warm, level)
    if not curves:
        return None, notes
    _draw(curves, warmups, evaluated, out)
    return out, notes


def band_kind(curves: dict[str, SeedCurve]) -> str:
    """min-max while every series has few seeds (a standard error of 2 or 3 says little), else ± SE."""
    return "min-max" if max(c.seeds for c in curves.values()) <= MAX_MIN_MAX_SEEDS else "± SE"


def _draw(
    curves: dict[str, SeedCurve],
    warmups: dict[str, tuple[Warmup | None, float | None]],
    evaluated: bool,
    out: Path,
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    kind = band_kind(curves)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for (label, curve), colour in zip(curves.items(), palette(len(curves)), strict=True):
        named = f"{label} ({seed_count(curve.seeds)})"
        ax.plot(curve.steps, curve.mean, "o-" if evaluated else "-", ms=3, lw=1.4, color=colour, label=named)
        if curve.seeds > 1:
            low, high = curve.band(kind)
            ax.fill_between(curve.steps, low, high, color=colour, alpha=0.2, lw=0)
        warm, level = warmups[label]
        if warm is not None:
            ax.axvline(warm.steps, color=colour, ls=":", lw=1)
            if level is not None:
                marker = f"{label}: its warm-up's episodes ({warm.text})"
                ax.plot([warm.steps], [level], "x", ms=7, mew=1.5, color=colour, label=marker)
    handles, _ = ax.get_legend_handles_labels()
    handles.append(Line2D([], [], color="grey", ls=":", lw=1, label="end of the warm-up (no learning before)"))
    if evaluated:
        ax.set_ylabel("boxes, periodic greedy evaluation")
        ax.set_title("greedy episodes on held-out seeds, every run.eval_every steps", fontsize=9)
    else:
        ax.set_ylabel("boxes per training episode")
        ax.set_title("epsilon-greedy training episodes, mean of the last 20 (no periodic evaluation)", fontsize=9)
    ax.set_xlabel("env steps (warm-up included)")
    ax.grid(alpha=0.3)
    title = f"line: mean over training seeds; band (2+ seeds): their {kind}"
    ax.legend(handles=handles, fontsize=7.5, title=title, title_fontsize=7.5, **LEGEND_OUTSIDE)
    save_atomic(fig, out)
    plt.close(fig)


LEGEND_OUTSIDE = {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0), "borderaxespad": 0.0}


def save_atomic(fig: Any, out: Path, dpi: int = 120) -> None:
    """PNG written beside, then renamed over; the canvas grows to hold a legend outside the axes."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    fig.savefig(tmp, dpi=dpi, format="png", bbox_inches="tight")
    os.replace(tmp, out)


def plot_learning_curve(run_dir: str | Path, out: str | Path, title: str | None = None) -> Path:
    """One run's training panels (and its periodic evaluation beside the training boxes), the warm-up
    shaded, one legend below the panels."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run_dir = Path(run_dir)
    warm = warmup_of(run_dir)
    fig, axes = plt.subplots(1, len(PANELS), figsize=(4 * len(PANELS), 3.2))
    for ax, (name, label) in zip(axes, PANELS, strict=True):
        steps, values = read_scalar(run_dir, name)
        ax.plot(steps, values, lw=1.2, color="C0", label="training (last 20 episodes, epsilon-greedy)")
        if name == TRAINING and has_scalar(run_dir, EVALUATION):
            val_steps, val = read_scalar(run_dir, EVALUATION)
            ax.plot(
                val_steps, val, "o--", lw=1.2, ms=3, color="C1", label="periodic greedy evaluation (held-out seeds)"
            )
        if warm is not None:
            ax.axvspan(0, warm.steps, color="0.85", lw=0, label=f"warm-up ({warm.text})")
        ax.set_xlabel("env steps")
        ax.set_title(label, fontsize=10)
        ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.suptitle(title or run_dir.name, fontsize=10)
    fig.tight_layout()
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=len(handles), fontsize=8)
    out = Path(out)
    save_atomic(fig, out, dpi=110)
    plt.close(fig)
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

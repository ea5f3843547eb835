"""results.md and boxes_over_time.png from the harness trials' trials.json files (run.sh writes them).

python experiments/deploy_trials/report.py
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
CELLS = (  # folder, policy, box-wall friction, the paper's real-world mean (5 trials, T_max 25 min)
    ("herd_friction1", "HeRD (shipped, lite-60k)", 1.0, 8.0),
    ("herd_friction3", "HeRD (shipped, lite-60k)", 3.0, 8.0),
    ("sam_friction1", "SAM (shipped, lite-60k, SmallEmpty)", 1.0, 3.2),
    ("sam_friction3", "SAM (shipped, lite-60k, SmallEmpty)", 3.0, 3.2),
)


def load(folder: str) -> list[dict] | None:
    path = HERE / folder / "trials.json"
    return json.loads(path.read_text())["trials"] if path.is_file() else None


def mean_se(values: list[float]) -> str:
    arr = np.asarray(values, dtype=float)
    se = arr.std(ddof=1) / math.sqrt(len(arr)) if len(arr) > 1 else float("nan")
    return f"{arr.mean():.1f} ± {se:.1f}" if len(arr) > 1 else f"{arr.mean():.1f}"


def table() -> str:
    lines = [
        "| policy | box-wall friction | trials | boxes in 25 min (mean ± SE) | per trial | minutes to the last box "
        "| odometry (m) | paper, real robot |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for folder, policy, friction, paper in CELLS:
        rows = load(folder)
        if not rows:
            lines.append(f"| {policy} | {friction:g} | 0 | not run | | | | {paper:.1f} of 10 |")
            continue
        boxes = [r["boxes"] for r in rows]
        last = [max(r["deliveries_s"]) / 60 if r["deliveries_s"] else float("nan") for r in rows]
        lines.append(
            f"| {policy} | {friction:g} | {len(rows)} | {mean_se(boxes)} of {rows[0]['of']} "
            f"| {', '.join(str(b) for b in boxes)} | {', '.join(f'{m:.1f}' for m in last)} "
            f"| {mean_se([r['odometry_m'] for r in rows])} | {paper:.1f} of 10 |"
        )
    return "\n".join(lines)


def plot(path: Path) -> None:
    fig, ax = plt.subplots(figsize=(7, 4))
    colours = {"herd": "tab:blue", "sam": "tab:orange"}
    for folder, policy, friction, _ in CELLS:
        rows = load(folder) or []
        for i, r in enumerate(rows):
            t = np.r_[0.0, np.sort(r["deliveries_s"]) / 60, r["minutes"]]
            n = np.r_[0, np.arange(1, len(r["deliveries_s"]) + 1), len(r["deliveries_s"])]
            label = f"{policy.split(' ')[0]}, wall friction {friction:g}" if i == 0 else None
            ax.step(
                t,
                n,
                where="post",
                color=colours[folder.split("_")[0]],
                ls="-" if friction == 1 else "--",
                alpha=0.8,
                label=label,
            )
    ax.set_xlabel("robot time (min)")
    ax.set_ylabel("boxes delivered")
    ax.set_xlim(0, 25)
    ax.set_ylim(0, 10.5)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title("Sim-to-real harness, small_empty, TurtleBot3 Burger limits")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    plot(HERE / "boxes_over_time.png")
    (HERE / "results.md").write_text("# Harness trials\n\n" + table() + "\n")
    print(table())


if __name__ == "__main__":
    main()

"""HeRD with a wider lite Q-network against the lite-60k HeRD rows with the default one (issue 20: is the
Q-network's size why HeRD drives 1.36 to 1.69x the paper's distance?).

    python experiments/qnet_width_60k/compare.py > experiments/qnet_width_60k/results.md

Per room: boxes, the reference's chord distance (the paper's figure), odometry, steps per box and metres
per step of every training seed's best checkpoint over eval seeds 1 and 2 (20 episodes each); a row is the
mean over its training seeds ± their standard error (herd.evaluation.seed_rows). The default rows are
experiments/tables_60k/runs/herd_seed*, the wide rows runs/wide_seed* here.
"""

from __future__ import annotations

from pathlib import Path

from herd.evaluation.seed_rows import comparison_report

HERE = Path(__file__).resolve().parent
DEFAULT = "HeRD, lite Q-network (tables_60k)"
WIDE = "HeRD, wide lite Q-network (here)"
ROWS = {
    DEFAULT: sorted((HERE.parent / "tables_60k" / "runs").glob("herd_seed*")),
    WIDE: sorted((HERE / "runs").glob("wide_seed*")),
}


def main() -> None:
    title = "HeRD's Q-network: wider (32/64/64, a block per level) against the lite default (16/32/64)"
    heading = "wide − lite (± both rows' training-seed errors combined)"
    difference = (WIDE, DEFAULT, heading, ["boxes", "distance", "odometry", "steps per box"])
    command = "python experiments/qnet_width_60k/compare.py"
    print(comparison_report(title, command, ROWS, difference=difference), end="")


if __name__ == "__main__":
    main()

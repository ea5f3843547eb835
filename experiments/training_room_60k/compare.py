"""HeRD trained in the reference's training room as committed (small_mixed) against the lite-60k HeRD rows
trained in the paper's large rooms (issue 20: is the training room why HeRD's small-room distance is 1.7x
the paper's?).

    python experiments/training_room_60k/compare.py > experiments/training_room_60k/results.md

Per room: boxes, the reference's chord distance (the paper's figure), odometry, steps per box and metres
per step of every training seed's best checkpoint over eval seeds 1 and 2 (20 episodes each); a row is the
mean over its training seeds ± their standard error (herd.evaluation.seed_rows). The large-room rows are
experiments/tables_60k/runs/herd_seed*, the small_mixed rows runs/small_mixed_seed* here.
"""

from __future__ import annotations

from pathlib import Path

from herd.evaluation.seed_rows import COLUMNS, comparison_report

HERE = Path(__file__).resolve().parent
LARGE = "HeRD, trained in large_mixed (tables_60k)"
SMALL = "HeRD, trained in small_mixed (here)"
ROWS = {
    LARGE: sorted((HERE.parent / "tables_60k" / "runs").glob("herd_seed*")),
    SMALL: sorted((HERE / "runs").glob("small_mixed_seed*")),
}


def main() -> None:
    title = "HeRD's training room: the reference's as committed (small_mixed) against the paper's (large_mixed)"
    heading = "small_mixed − large_mixed (± both rows' training-seed errors combined)"
    difference = (SMALL, LARGE, heading, COLUMNS[:3])
    command = "python experiments/training_room_60k/compare.py"
    print(comparison_report(title, command, ROWS, difference=difference), end="")


if __name__ == "__main__":
    main()

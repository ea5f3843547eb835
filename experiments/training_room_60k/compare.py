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

from herd.evaluation.seed_rows import difference_lines, intro_lines, read_rows, run_lines, schedule_lines, table_lines

HERE = Path(__file__).resolve().parent
LARGE = "HeRD, trained in large_mixed (tables_60k)"
SMALL = "HeRD, trained in small_mixed (here)"
ROWS = {
    LARGE: sorted((HERE.parent / "tables_60k" / "runs").glob("herd_seed*")),
    SMALL: sorted((HERE / "runs").glob("small_mixed_seed*")),
}


def main() -> None:
    values = read_rows(ROWS)
    print("# HeRD's training room: the reference's as committed (small_mixed) against the paper's (large_mixed)\n")
    print("\n".join(intro_lines("python experiments/training_room_60k/compare.py")))
    print("\n".join(run_lines(values)))
    print("\n".join(schedule_lines(ROWS)))
    print()
    print("\n".join(table_lines(values)))
    print("\n## small_mixed − large_mixed (± both rows' training-seed errors combined)\n")
    print("\n".join(difference_lines(values, SMALL, LARGE)))


if __name__ == "__main__":
    main()

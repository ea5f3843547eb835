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

from herd.evaluation.seed_rows import difference_lines, intro_lines, read_rows, run_lines, schedule_lines, table_lines

HERE = Path(__file__).resolve().parent
DEFAULT = "HeRD, lite Q-network (tables_60k)"
WIDE = "HeRD, wide lite Q-network (here)"
ROWS = {
    DEFAULT: sorted((HERE.parent / "tables_60k" / "runs").glob("herd_seed*")),
    WIDE: sorted((HERE / "runs").glob("wide_seed*")),
}


def main() -> None:
    values = read_rows(ROWS)
    print("# HeRD's Q-network: wider (32/64/64, a block per level) against the lite default (16/32/64)\n")
    print("\n".join(intro_lines("python experiments/qnet_width_60k/compare.py")))
    print("\n".join(run_lines(values)))
    print("\n".join(schedule_lines(ROWS)))
    print()
    print("\n".join(table_lines(values)))
    print("\n## wide − lite (± both rows' training-seed errors combined)\n")
    print("\n".join(difference_lines(values, WIDE, DEFAULT, ["boxes", "distance", "odometry", "steps per box"])))


if __name__ == "__main__":
    main()

"""HeRD with the strategic low level against the lite-60k HeRD rows with the avoiding one, and SAM (is the
paper's box strategy in the demonstrations where HeRD's distance saving comes from?).

    python experiments/strategic_60k/compare.py > experiments/strategic_60k/results.md

Per room: boxes, the reference's chord distance (the paper's figure), odometry, steps per box and metres
per step of every training seed's best checkpoint over eval seeds 1 and 2 (20 episodes each); a row is the
mean over its training seeds ± their standard error (herd.evaluation.seed_rows). The avoiding rows are
experiments/tables_60k/runs/herd_seed*, SAM's experiments/tables_60k/runs/sam_<room>_seed*, the strategic
rows runs/strategic_seed* here.
"""

from __future__ import annotations

from pathlib import Path

from herd.evaluation.seed_rows import comparison_report, difference_lines, read_rows

HERE = Path(__file__).resolve().parent
AVOID = "HeRD, low level on avoiding demonstrations (tables_60k)"
STRATEGIC = "HeRD, low level on strategic demonstrations (here)"
ROWS = {
    AVOID: sorted((HERE.parent / "tables_60k" / "runs").glob("herd_seed*")),
    STRATEGIC: sorted((HERE / "runs").glob("strategic_seed*")),
}
SAM = "SAM, trained in each room (tables_60k)"
SAM_RUNS = sorted((HERE.parent / "tables_60k" / "runs").glob("sam_*_seed*"))


def main() -> None:
    title = "HeRD's low level trained on strategic demonstrations against the avoiding demonstrator's"
    heading = "strategic − avoiding (± both rows' training-seed errors combined)"
    difference = (STRATEGIC, AVOID, heading, ["boxes", "distance", "odometry", "steps per box"])
    command = "python experiments/strategic_60k/compare.py"
    print(comparison_report(title, command, {**ROWS, SAM: SAM_RUNS}, difference=difference), end="")
    heading = "## strategic − SAM (± both rows' training-seed errors combined)"
    values = read_rows({STRATEGIC: ROWS[STRATEGIC], SAM: SAM_RUNS})
    print("", heading, "", *difference_lines(values, STRATEGIC, SAM, ["boxes", "distance", "odometry"]), sep="\n")


if __name__ == "__main__":
    main()

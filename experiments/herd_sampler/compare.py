"""HeRD trained with the DDPM-15 sampler against the lite-60k HeRD rows trained with DDIM-15 (issue 20).

    python experiments/herd_sampler/compare.py > experiments/herd_sampler/results.md

Per room: boxes, the reference's chord distance (the paper's figure), odometry, steps per box and metres
per step (herd.evaluation.step_ratios) of every training seed's best checkpoint, each seed over its 40
episodes (eval seeds 1 and 2, 20 each); a row is the mean over its training seeds ± their standard error.
The DDIM rows are experiments/tables_60k/runs/herd_seed*, the DDPM rows runs/ddpm_seed* here.
"""

from __future__ import annotations

from pathlib import Path

from herd.evaluation.seed_rows import comparison_report

HERE = Path(__file__).resolve().parent
ROWS = {  # row -> its run folders
    "HeRD, DDIM-15 (tables_60k)": sorted((HERE.parent / "tables_60k" / "runs").glob("herd_seed*")),
    "HeRD, DDPM-15 (here)": sorted((HERE / "runs").glob("ddpm_seed*")),
}


def main() -> None:
    title = "HeRD's sampler, trained: DDPM-15 (the reference code's) against DDIM-15 (the paper's text)"
    command = "python experiments/herd_sampler/compare.py"
    print(comparison_report(title, command, ROWS, schedule=False), end="")


if __name__ == "__main__":
    main()

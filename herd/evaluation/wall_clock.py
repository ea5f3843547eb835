"""A training run's wall-clock, summed from its own speed log, so that a run resumed across sittings counts
every leg (file timestamps only see the last start).

    python -m herd.evaluation.wall_clock RUN_DIR [--out wall_clock.json]

Each row of `logs/*/scalars/time/env_steps_per_s.csv` covers the env steps since the previous row at that
speed, periodic evaluations and checkpoints included; the time is the sum of steps / speed. What it leaves
out: start-up (the env and networks built before the first step) and the final save.
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
from pathlib import Path

SPEED_LOG = "scalars/time/env_steps_per_s.csv"


def speed_log(run_dir: Path) -> Path:
    """The run's one speed log; a clear error if it has none or several (two loggers' names)."""
    found = sorted(Path(run_dir).glob(f"logs/*/{SPEED_LOG}"))
    if len(found) != 1:
        what = "no" if not found else f"{len(found)}"
        raise FileNotFoundError(f"{run_dir}: {what} speed logs logs/*/{SPEED_LOG} (train it with a csv logger)")
    return found[0]


def training_minutes(run_dir: Path) -> tuple[float, int]:
    """(minutes, last logged env step). A row whose step is not past the previous one (a leg resumed from an
    earlier checkpoint re-logs steps) is counted as one usual logging interval: that time was spent too."""
    log = speed_log(run_dir)
    with open(log, newline="") as f:
        rows = [(int(float(step)), float(speed)) for step, speed in csv.reader(f)]
    if not rows:
        raise ValueError(f"{log} is empty")
    gaps = [b[0] - a[0] for a, b in zip(rows[:-1], rows[1:], strict=True) if b[0] > a[0]]
    usual = statistics.median(gaps) if gaps else rows[0][0]
    seconds, previous = 0.0, 0
    for step, speed in rows:
        steps = step - previous if step > previous else usual
        if speed <= 0:
            raise ValueError(f"{log}: speed {speed} at step {step} is not positive")
        seconds += steps / speed
        previous = step
    return seconds / 60, max(step for step, _ in rows)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--name", help="the run's name in the record (default: the folder's)")
    parser.add_argument("--out", type=Path, help="write the record here as JSON (default: print it)")
    args = parser.parse_args(argv)
    minutes, steps = training_minutes(args.run_dir)
    record = {"run": args.name or args.run_dir.name, "env_steps": steps, "wall_minutes": round(minutes)}
    text = json.dumps(record)
    if args.out is None:
        print(text)
    else:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()

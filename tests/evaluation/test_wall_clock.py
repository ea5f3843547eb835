"""herd.evaluation.wall_clock: a run's minutes from its speed log, every resumed leg counted."""

import json
from pathlib import Path

import pytest

from herd.evaluation.wall_clock import main, training_minutes

SHIPPED = Path(__file__).resolve().parents[2] / "experiments" / "tables_lite" / "runs" / "herd_seed0"


def _run(tmp_path: Path, rows: list[tuple[int, float]], logger: str = "herd") -> Path:
    log = tmp_path / "run" / "logs" / logger / "scalars" / "time" / "env_steps_per_s.csv"
    log.parent.mkdir(parents=True, exist_ok=True)
    log.write_text("".join(f"{step},{speed}\n" for step, speed in rows))
    return tmp_path / "run"


def test_each_row_is_its_steps_at_its_speed(tmp_path):
    run = _run(tmp_path, [(100, 10.0), (200, 5.0), (300, 2.0)])  # 10 s + 20 s + 50 s
    assert training_minutes(run) == (pytest.approx(80 / 60), 300)


def test_a_leg_resumed_from_an_earlier_checkpoint_still_counts_its_time(tmp_path):
    # stopped after logging 300, resumed from the checkpoint at 250: the 300 row comes again
    run = _run(tmp_path, [(100, 10.0), (200, 10.0), (300, 10.0), (300, 10.0), (400, 10.0)])
    assert training_minutes(run) == (pytest.approx(50 / 60), 400)


def test_a_run_without_a_speed_log_or_with_a_bad_one_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="no speed logs"):
        training_minutes(tmp_path)
    with pytest.raises(ValueError, match="speed 0.0 at step 200 is not positive"):
        training_minutes(_run(tmp_path, [(100, 10.0), (200, 0.0)]))


def test_the_cli_writes_the_record(tmp_path):
    out = tmp_path / "wall_clock.json"
    main([str(_run(tmp_path, [(100, 1.0), (200, 1.0)])), "--name", "x_seed0", "--out", str(out)])
    assert json.loads(out.read_text()) == {"run": "x_seed0", "env_steps": 200, "wall_minutes": 3}


def test_the_shipped_herd_run_took_what_its_file_times_said():
    # run.sh once timed it by file timestamps (config.yaml to the last checkpoint): 74 min
    minutes, steps = training_minutes(SHIPPED)
    assert steps == 21000 and 74 <= minutes < 76

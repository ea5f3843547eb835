"""herd.bench.eval: both evaluations of one checkpoint, their wall-clocks and whether their rows match."""

from pathlib import Path

import pytest

from herd.bench.eval import KEYS, bench, main

SAM = Path(__file__).resolve().parents[2] / "experiments" / "sam_small_empty" / "seed0" / "checkpoint_best"


def test_the_record_has_both_times_and_the_rows_match():
    record = bench(SAM, ["small_empty"], episodes=2, workers=2, max_steps=2)
    assert set(record) == set(KEYS)
    assert record["rows_match"] is True and record["workers"] == 2
    assert record["serial_s"] > 0 and record["parallel_s"] > 0
    assert record["parallel_over_serial"] == pytest.approx(record["parallel_s"] / record["serial_s"])


@pytest.mark.parametrize(
    ("argv", "message"),
    [(["--episodes", "0"], "--episodes must be positive"), (["--workers", "none"], "--workers must be a positive")],
)
def test_bad_options_are_usage_errors(argv, message, capsys):
    with pytest.raises(SystemExit) as stop:
        main([str(SAM), *argv])
    assert stop.value.code == 2 and message in capsys.readouterr().err

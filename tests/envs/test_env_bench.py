"""python -m herd.bench.env: output schema and arguments (tiny runs; the numbers are the lead's to take)."""

from __future__ import annotations

import json

import pytest

from herd.bench import env as bench
from herd.envs import LAYOUTS

KEYS = {"layout", "impl", "workers", "steps", "seconds", "steps_per_s", "episodes_ended", "physics_dt"}


def test_world_env_and_parallel_print_one_json_line_each(capsys):
    argv = ["--layout", "small_empty", "--steps", "4", "--seed", "1", "--json", "--physics-dt", "0.004"]
    records = bench.main([*argv, "--impl", "world", "--impl", "env", "--impl", "parallel", "--workers", "2"])
    lines = [json.loads(line) for line in capsys.readouterr().out.strip().splitlines()]
    assert lines == records and [r["impl"] for r in records] == ["world", "env", "parallel"]
    for rec in records:
        assert set(rec) >= KEYS and rec["steps"] == 4 and rec["physics_dt"] == 0.004 and rec["seconds"] > 0
    assert records[2]["workers"] == 2
    assert "env_overhead" in records[1]


def test_arguments(capsys):
    assert bench.parse_args(["--layout", "all"]).layout == list(LAYOUTS)
    args = bench.parse_args(["--layout", "small_empty", "--layout", "large_divider"])
    assert args.layout == ["small_empty", "large_divider"] and args.impl == ["world", "env"]
    for bad in (["--layout", "tiny"], ["--steps", "0"], ["--physics-dt", "-1"], ["--impl", "gpu"]):
        with pytest.raises(SystemExit):
            bench.parse_args(bad)
    assert "unknown layout" in capsys.readouterr().err


def test_no_skip_steps_pymunk_every_step(capsys):
    off = bench.main(["--steps", "3", "--json", "--impl", "world", "--no-skip"])[0]
    on = bench.main(["--steps", "3", "--json", "--impl", "world"])[0]
    assert off["skip_free_motion"] is False and on["skip_free_motion"] is True
    # same actions: the same physics steps, all of them in pymunk without skipping
    assert off["physics_steps_per_step"] == on["physics_steps_per_step"] == off["pymunk_steps_per_step"] > 0
    assert on["pymunk_steps_per_step"] < on["physics_steps_per_step"]

"""`python -m herd.bench.dqn` runs end to end and prints one valid JSON line."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from herd.bench.dqn import bench

ROOT = Path(__file__).resolve().parents[2]


def test_bench_cli_json():
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    cmd = [sys.executable, "-m", "herd.bench.dqn", "--qnet", "lite", "--batch-size", "8", "--iters", "2"]
    cmd += ["--warmup", "1", "--act-iters", "3", "--threads", "1", "--json"]
    out = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=120, check=True)
    lines = [ln for ln in out.stdout.splitlines() if ln.strip()]
    assert len(lines) == 1
    rec = json.loads(lines[0])
    for key in ("qnet", "batch_size", "params", "gflops_forward", "update_ms", "updates_per_s", "act_ms"):
        assert key in rec, key
    assert rec["qnet"] == "lite" and rec["batch_size"] == 8 and rec["threads"] == 1
    assert rec["update_ms"] > 0 and rec["act_ms"] > 0 and rec["params"] > 0
    # the figures describe the network that was timed, and the median update is no faster than the fastest
    from herd.models import make_qnet
    from herd.models.flops import count_flops, count_params

    net = make_qnet("lite")
    assert rec["params"] == count_params(net) and rec["gflops_forward"] == count_flops(net, batch_size=1) / 1e9
    assert rec["update_ms"] >= rec["update_ms_min"] > 0
    assert "torch" in rec


def test_bench_rejects_bad_counts():
    with pytest.raises(ValueError, match="iters"):
        bench("lite", iters=0)

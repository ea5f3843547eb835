#!/usr/bin/env bash
# The dt fidelity check: task statistics of fixed policies at 0.002 s (reference) and coarser steps.
#   bash experiments/physics_dt/run.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
py=.venv/bin/python
out=experiments/physics_dt
{
  $py -m herd.bench.fidelity --policy random --layout small_empty --layout small_columns --layout large_columns \
    --layout large_divider --episodes 60 --steps 40 --dt 0.002 0.01 --json
} > $out/random_policy.jsonl
{
  $py -m herd.bench.fidelity --policy greedy --layout small_empty --layout small_columns --layout large_columns \
    --episodes 40 --steps 40 --dt 0.002 0.01 --json
  $py -m herd.bench.fidelity --policy greedy --layout small_empty --episodes 40 --steps 40 --dt 0.005 --json
  $py -m herd.bench.fidelity --policy greedy --layout small_empty --episodes 40 --steps 40 --dt 0.01 --iterations 30 --json
} > $out/greedy_policy.jsonl

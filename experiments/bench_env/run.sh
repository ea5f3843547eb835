#!/usr/bin/env bash
# Side-by-side env throughput, one run: the published Bench-NPIN box-delivery env
# (../shared/bench/run-reference) and herd, same protocol (uniform random spatial actions, seeded,
# one process; reset on episode end).
#   bash experiments/bench_env/run.sh [STEPS] > experiments/bench_env/results.jsonl
set -euo pipefail
cd "$(dirname "$0")/../.."
steps=${1:-300}
ref=${HERD_REFERENCE:-../shared/bench/run-reference}
bench=(.venv/bin/python -m herd.bench.env --steps "$steps" --seed 0 --json)
for layout in small_empty small_columns large_columns large_divider; do
  "$ref" --layout "$layout" --steps "$steps" --seed 0
  "${bench[@]}" --layout "$layout" --impl world --impl env                # default physics (dt 0.002 s)
  "${bench[@]}" --layout "$layout" --impl world --no-skip                  # pymunk every physics step
  "${bench[@]}" --layout "$layout" --impl world --physics-dt 0.01         # the named speed option
  "${bench[@]}" --layout "$layout" --impl parallel --workers 1
  "${bench[@]}" --layout "$layout" --impl parallel --workers 2
done

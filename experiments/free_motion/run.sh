#!/usr/bin/env bash
# physics.skip_free_motion on against off: per-step agreement, task statistics and speed.
#   bash experiments/free_motion/run.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
py=.venv/bin/python
out=experiments/free_motion
$py -m herd.bench.free_motion --layout small_empty --layout small_columns --layout large_columns \
  --layout large_divider --episodes 4 --steps 10 > $out/results.jsonl
for flag in "" "--no-skip"; do
  name=$([ -z "$flag" ] && echo skip || echo no_skip)
  {
    $py -m herd.bench.fidelity --policy random --layout small_empty --layout large_columns --episodes 40 --steps 40 \
      --dt 0.002 --json $flag
    $py -m herd.bench.fidelity --policy greedy --layout small_empty --layout large_columns --episodes 40 --steps 40 \
      --dt 0.002 --json $flag
  } > $out/fidelity_$name.jsonl
done

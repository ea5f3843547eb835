#!/usr/bin/env bash
# Does a busy neighbour core erase the cheaper update's gain? The lite update's options in turns
# (herd.bench.update_options, pinned to core 0) alone, then beside the world's random-action loop pinned to
# core 1 (what the actor does in overlapped training), twice each. One JSON line per run in contention.jsonl.
#   bash experiments/speed/contention.sh      # nothing else on the cores (about 3 min)
set -euo pipefail
cd "$(dirname "$0")/../.."
py=.venv/bin/python
out=experiments/speed/contention.jsonl
: > "$out"
update() { taskset -c 0 $py -m herd.bench.update_options --rounds 5 --block 6 --options bf16+channels_last --json |
  sed "s/^{/{\"beside\": \"$1\", /" >> "$out"; }
for _ in 1 2; do
  update nothing
  taskset -c 1 $py -m herd.bench.env --layout large_columns --steps 3000 --seed 0 --impl world --json > /dev/null &
  co=$!
  sleep 8  # past the world's start-up
  update world
  kill "$co"; wait "$co" 2> /dev/null || true
done

#!/usr/bin/env bash
# Minor page faults per lite Double DQN update (batch 32, one thread) with glibc's own malloc thresholds and
# with freed memory retained (herd.io.allocator, the default), float32 and bf16 + channels-last; one
# herd.bench.dqn JSON line each in faults.jsonl. Faults are counts, not timings: other work on the cores
# leaves them as they are (the timings in these lines are not quoted).
#   bash experiments/speed/faults.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
out=experiments/speed/faults.jsonl
: > "$out"
for opts in "" "--bf16 --channels-last"; do
  for keep in "--no-retain-freed-memory" ""; do
    # shellcheck disable=SC2086
    .venv/bin/python -m herd.bench.dqn --qnet lite --batch-size 32 --iters 30 --warmup 5 --threads 1 --json \
      $opts $keep >> "$out"
  done
done
.venv/bin/python -c "
import json
for line in open('$out'):
    r = json.loads(line)
    print(f\"bf16={r['bf16']!s:5} channels_last={r['channels_last']!s:5} retained={r['retain_freed_memory']!s:5} \"
          f\"faults/update {r['minor_faults_per_update']:7.1f}\")"

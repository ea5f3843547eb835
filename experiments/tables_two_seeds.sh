#!/usr/bin/env bash
# The paper's tables on evaluation seeds 1 (the reference's) and 2, 20 episodes per environment, written to
# OUT/tables_seed{1,2}: the two seeds side by side, one core and one torch thread each (torch's default of
# one thread per core made two of them oversubscribe the 2 cores and run HeRD's episodes about 10x slower,
# measured). Evaluations already in a run's eval/ folder are reused. curves.png (training logs, the same
# whatever the eval seed) is drawn once, in tables_seed1.
# Usage (from the repository root): bash experiments/tables_two_seeds.sh OUT CURVES RUN_DIR [RUN_DIR ...]
set -euo pipefail
out=${1:?output folder}; curves=${2?experiments drawn in curves.png}; shift 2
jobs_=()
for seed in 1 2; do
  mkdir -p "$out/tables_seed$seed"
  drawn=$curves; [ "$seed" = 1 ] || drawn=""
  .venv/bin/python -m herd.tables "$@" --out "$out/tables_seed$seed" --episodes 20 --seed "$seed" \
    --videos 1 --curves "$drawn" --no-progress --threads 1 > "$out/tables_seed$seed/herd_tables.log" 2>&1 &
  jobs_+=($!)
done
status=0
for job in "${jobs_[@]}"; do wait "$job" || status=1; done
cat "$out"/tables_seed{1,2}/herd_tables.log
[ "$status" -eq 0 ] || { echo "herd.tables failed: see $out/tables_seed*/herd_tables.log" >&2; exit 1; }

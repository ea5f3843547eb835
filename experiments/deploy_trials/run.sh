#!/usr/bin/env bash
# The harness trials: shipped lite-60k HeRD and SmallEmpty SAM in small_empty, T_max = 25 min of robot time,
# at the simulator's box-wall friction (1.0) and at 3.0. CPU-bound: run niced, one torch thread each.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=experiments/deploy_trials
HERD=experiments/tables_60k/runs/herd_seed0/checkpoints/best
SAM=experiments/tables_60k/runs/sam_small_empty_seed0/checkpoints/best
TRIALS=${TRIALS:-5}
HIGH_TRIALS=${HIGH_TRIALS:-5}
run() {  # name checkpoint trials friction gifs
  nice -n 15 .venv/bin/python -m herd.deploy "$2" --trials "$3" --minutes 25 --box-wall-friction "$4" \
    --threads 1 --out "$OUT/$1" --gif "$5" --gif-every-s 15 > "$OUT/$1.log" 2>&1
}
# one process per cell; each writes trials.json after every trial, so a run stopped early keeps what it finished
run herd_friction1 $HERD "$TRIALS" 1.0 1 &
run sam_friction1 $SAM "$TRIALS" 1.0 1 &
run herd_friction3 $HERD "$HIGH_TRIALS" 3.0 0 &
run sam_friction3 $SAM "$HIGH_TRIALS" 3.0 0 &
wait

#!/usr/bin/env bash
# Learning equivalence of run.collector=sync and run.collector=overlap (issue "Training throughput"):
# SAM on small_empty, training seeds 0, 1, 2 in each mode, 20,000 env steps after the 1,000-step warm-up
# (the issue's schedule; the lite-20k tables' SAM settings), periodic evaluation every 5,000 steps (5
# episodes, held-out stream seed 1000) keeping checkpoints/best. The overlapped runs also compile the
# Q-network (run.compile=true), as the faster mode does. Then each run's best checkpoint on eval seeds 1
# and 2, 20 episodes each, and the table (equivalence.md). (The sync runs here were trained when sync was the
# default, so their run folders' names lack run.collector; the evaluation finds either spelling.)
#   bash experiments/train_speed/equivalence.sh train      # the six runs, side by side, one thread each
#   bash experiments/train_speed/equivalence.sh evaluate   # once they are done: ship, evaluate, table
set -euo pipefail
cd "$(dirname "$0")/../.."
out=experiments/train_speed/equivalence
py=$PWD/.venv/bin/python
C="+experiment=sam env=small_empty trainer.total_steps=20000 run.eval_episodes=5 run.threads=1 \
run.progress_bar=false eval.log_videos=false eval.episodes=0 run.max_wall_minutes=150"
case "${1:-}" in
  train)
    mkdir -p "$out"
    for seed in 0 1 2; do
      for mode in sync overlap; do
        extra="run.collector=sync"; [ "$mode" = overlap ] && extra="run.collector=overlap run.compile=true"
        OMP_NUM_THREADS=1 nohup $py -m herd.train $C seed=$seed $extra > "$out/train_${mode}_seed$seed.log" 2>&1 &
      done
    done
    wait ;;
  evaluate)
    for src in runs/sam/env-small_empty__experiment-sam__*seed-*__trainer.total_steps-20000; do
      seed=$(echo "$src" | sed 's/.*seed-\([0-9]*\).*/\1/')
      mode=sync; case "$src" in *run.collector-overlap*) mode=overlap ;; esac
      dst="$out/${mode}_seed$seed"
      bash experiments/ship_run.sh "$src" "$dst" "${mode}_seed$seed"
      for eseed in 1 2; do
        OMP_NUM_THREADS=1 $py -m herd.evaluate "$dst/checkpoints/best" --episodes 20 --seed $eseed --videos 0 \
          --threads 1 --out "$dst/eval_seed$eseed" --overwrite > /dev/null &
      done
      wait
    done
    $py experiments/train_speed/equivalence_table.py "$out" > experiments/train_speed/equivalence.md
    cat experiments/train_speed/equivalence.md ;;
  *) echo "usage: $0 train|evaluate" >&2; exit 2 ;;
esac

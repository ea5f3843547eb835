#!/usr/bin/env bash
# Learning check of the cheaper update (run.channels_last=true run.bf16=true): SAM on small_empty,
# training seeds 0, 1, 2, 20,000 env steps after the 1,000-step warm-up, the synchronous loop at one
# thread; the same settings as experiments/train_speed/equivalence.sh's fp32 sync runs, which are the
# baseline (their scores and evaluations are committed there). Then each best checkpoint on eval seeds 1
# and 2, 20 episodes each, and the table (update_learning.md).
#   bash experiments/speed/update_learning.sh train      # three runs side by side, one thread each
#   bash experiments/speed/update_learning.sh evaluate   # once they are done: ship, evaluate, table
set -euo pipefail
cd "$(dirname "$0")/../.."
out=experiments/speed/update_learning
py=$PWD/.venv/bin/python
C="+experiment=sam env=small_empty trainer.total_steps=20000 run.eval_episodes=5 run.threads=1 \
run.progress_bar=false eval.log_videos=false eval.episodes=0 run.max_wall_minutes=150 run.collector=sync \
run.channels_last=true run.bf16=true"
case "${1:-}" in
  train)
    mkdir -p "$out"
    for seed in 0 1 2; do
      OMP_NUM_THREADS=1 nohup $py -m herd.train $C seed=$seed run.name=update_clbf16_seed$seed \
        > "$out/train_seed$seed.log" 2>&1 &
      echo "seed $seed: pid $!"
    done ;;
  evaluate)
    for seed in 0 1 2; do
      dst="$out/clbf16_seed$seed"
      bash experiments/ship_run.sh "runs/sam/update_clbf16_seed$seed" "$dst" "clbf16_seed$seed"
      for eseed in 1 2; do
        OMP_NUM_THREADS=1 $py -m herd.evaluate "$dst/checkpoints/best" --episodes 20 --seed $eseed --videos 0 \
          --threads 1 --out "$dst/eval_seed$eseed" --overwrite > /dev/null &
      done
      wait
    done
    $py experiments/train_speed/equivalence_table.py experiments/train_speed/equivalence "$out" --modes sync clbf16 \
      > experiments/speed/update_learning.md
    cat experiments/speed/update_learning.md ;;
  *) echo "usage: $0 train|evaluate" >&2; exit 2 ;;
esac

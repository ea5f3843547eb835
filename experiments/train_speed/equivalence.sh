#!/usr/bin/env bash
# Learning equivalence of run.collector=sync and run.collector=overlap (issue "Training throughput"):
# SAM on small_empty, training seeds 0, 1, 2 in each mode, 10,000 env steps after the 1,000-step warm-up
# (half the issue's 20,000: the six runs share this sitting's 2 cores), periodic evaluation every 2,500
# steps (5 episodes per layout, held-out stream seed 1000) keeping checkpoints/best; then each run's best
# checkpoint on eval seeds 1 and 2, 20 episodes each, and the table (equivalence.md).
#   bash experiments/train_speed/equivalence.sh train      # the six runs, side by side, one thread each
#   bash experiments/train_speed/equivalence.sh evaluate   # once they are done
set -euo pipefail
cd "$(dirname "$0")/../.."
out=experiments/train_speed/equivalence
py=$PWD/.venv/bin/python
C="trainer.total_steps=10000 run.eval_every=2500 run.eval_episodes=5 run.threads=1 run.progress_bar=false \
eval.log_videos=false eval.episodes=0 run.max_wall_minutes=110 logger=csv"
case "${1:-}" in
  train)
    mkdir -p "$out"
    for seed in 0 1 2; do
      for mode in sync overlap; do
        extra=""; [ "$mode" = overlap ] && extra="run.collector=overlap"
        nohup $py -m herd.train +experiment=sam env=small_empty seed=$seed $extra $C > "$out/train_${mode}_seed$seed.log" 2>&1 &
      done
    done
    wait ;;
  evaluate)
    for src in runs/sam/+experiment=sam,env=small_empty,*trainer.total_steps=10000*; do
      seed=$(echo "$src" | sed 's/.*seed=\([0-9]*\).*/\1/')
      mode=sync; case "$src" in *run.collector=overlap*) mode=overlap ;; esac
      dst="$out/${mode}_seed$seed"
      mkdir -p "$dst/checkpoints/best"
      cp "$src/checkpoints/best/"{state.pt,config.json,score.json} "$dst/checkpoints/best/"
      $py -m herd.io.ship "$dst/checkpoints/best"
      rm -rf "$dst/logs"; cp -r "$src/logs" "$dst/logs"
      for eseed in 1 2; do
        $py -m herd.evaluate "$dst/checkpoints/best" --episodes 20 --seed $eseed --videos 0 --threads 1 \
          --out "$dst/eval_seed$eseed" --overwrite > /dev/null &
      done
      wait
    done
    $py experiments/train_speed/equivalence_table.py "$out" > experiments/train_speed/equivalence.md
    cat experiments/train_speed/equivalence.md ;;
  *) echo "usage: $0 train|evaluate" >&2; exit 2 ;;
esac

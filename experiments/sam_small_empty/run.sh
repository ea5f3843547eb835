#!/usr/bin/env bash
# SAM baseline on small_empty, lite Q-network, 3 training seeds, periodic evaluation and a best checkpoint.
# Training (each resumes from its run folder when started again; run.max_wall_minutes stops and checkpoints):
#   python -m herd.train +experiment=sam env=small_empty seed=0 eval.baselines=[random] eval.videos=1 \
#       run.progress_bar=false run.threads=1 run.collector=sync run.max_wall_minutes=100
#   python -m herd.train +experiment=sam env=small_empty seed=1 eval.videos=1 run.progress_bar=false \
#       run.threads=1 run.collector=sync run.max_wall_minutes=100
#   python -m herd.train +experiment=sam env=small_empty seed=2 eval.videos=1 run.progress_bar=false \
#       run.threads=1 run.collector=sync run.max_wall_minutes=110
# Evaluation on the test seeds (eval.seed=1, 20 episodes), as run for the tables in README.md:
#   bash experiments/sam_small_empty/run.sh RUNS_ROOT    (SEEDS="0 1" for a subset)
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=${1:-runs/sam}
seeds=${SEEDS:-0 1 2}
out=experiments/sam_small_empty
for s in $seeds; do
  run="$runs/+experiment=sam,env=small_empty,seed=$s"
  extra=(); [ "$s" = 0 ] && extra=(--baseline random)
  .venv/bin/python -m herd.evaluate "$run/checkpoints/best" --episodes 20 --videos 1 "${extra[@]}" \
    --out "$out/seed$s/eval_best" --overwrite
  .venv/bin/python -m herd.evaluate "$run/checkpoints/best" --episodes 20 --videos 0 \
    --set env.controller.stop_rule=main --out "$out/seed$s/eval_best_main_stop_rule" --overwrite
  .venv/bin/python -m herd.evaluate "$run" --episodes 20 --videos 0 --out "$out/seed$s/eval_last" --overwrite
  mkdir -p "$out/seed$s"
  cp "$run/checkpoints/best/score.json" "$out/seed$s/best_score.json"
  rm -rf "$out/seed$s/logs"; cp -r "$run/logs" "$out/seed$s/logs"
  .venv/bin/python -m herd.evaluation.curves "$out/seed$s" --out "$out/seed$s/learning_curve.png" \
    --title "SAM lite, small_empty, seed $s"
done
# The shipped checkpoints (no replay buffer):
for s in 0 1; do
  mkdir -p "$out/seed$s/checkpoint_best"
  cp "$runs/+experiment=sam,env=small_empty,seed=$s/checkpoints/best/"{state.pt,config.json,score.json} \
    "$out/seed$s/checkpoint_best/"
done

#!/usr/bin/env bash
# Ships runs into OUT/runs/NAME (experiments/ship_run.sh) and evaluates each one's best checkpoint in the
# paper's four rooms on eval seeds 1 and 2, 20 episodes each, the two seeds side by side, one process and torch thread
# each (herd.evaluate's default folders: eval/best_step_N and eval/best_step_N+eval.seed=2). For the side
# experiments set beside the lite-60k rows (experiments/herd_sampler, experiments/training_room_60k,
# experiments/qnet_width_60k), whose OUT/compare.py then writes OUT/results.md from every run shipped there.
# Usage (from the repository root): bash experiments/ship_and_evaluate.sh OUT NAME=RUN_DIR [NAME=RUN_DIR ...]
set -euo pipefail
out=${1:?output folder}; shift
for pair in "$@"; do
  name=${pair%%=*}; src=${pair#*=}
  bash experiments/ship_run.sh "$src" "$out/runs/$name" "$name"
  for seed in 1 2; do
    OMP_NUM_THREADS=1 .venv/bin/python -m herd.evaluate "$out/runs/$name/checkpoints/best" --episodes 20 \
      --seed "$seed" --videos 0 --threads 1 --workers 1 > "$out/runs/$name/eval_seed$seed.log" 2>&1 &
  done
  wait
done
if [ -f "$out/compare.py" ]; then
  .venv/bin/python "$out/compare.py" > "$out/results.md"
  cat "$out/results.md"
fi

#!/usr/bin/env bash
# Demonstrations with the paper's box strategy, collected as the paper's were, and the low level trained on
# them (from the repository root, one torch thread per process). Steps:
# 1. the strategic and the avoiding demonstrator side by side from the same snapshots, on the lite-60k SAM's
#    goals in large_empty (pairs_sam_goals/);
# 2. about 1,000 strategic drives to that SAM's goals (epsilon 0.1) in large_empty: 1,000 episodes, then 135
#    more appended to reach 1,000 kept demonstrations (13,748 training samples after suffix augmentation);
# 3. the lite diffusion low level on them, 8,000 optimizer steps (twice the shipped one's 4,000), shipped
#    slim to checkpoint_best/;
# 4. both low levels' paths in held-out rooms on the same SAM's goals (paths_strategic/, paths_avoid/);
# 5. a wider low level (1.07 M parameters) on the same data, its paths in the same rooms (paths_wide/).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=experiments/strategic_demos
sam=experiments/tables_60k/runs/sam_large_columns_seed0/checkpoints/best
data=${DATA:-data/strategic_demos}
export OMP_NUM_THREADS=1
.venv/bin/python -m herd.bench.demonstrator_pairs --demos 150 --per-room 10 --seed 1 --checkpoint "$sam" \
  --out "$out/pairs_sam_goals"
.venv/bin/python -m herd.collect demonstrator=strategic checkpoint="$sam" episodes=1000 out="$data" seed=0
.venv/bin/python -m herd.collect demonstrator=strategic checkpoint="$sam" episodes=135 out="$data" seed=0
.venv/bin/python -m herd.train +experiment=diffusion trainer.dataset="$data" run.name=strategic_lite \
  trainer.total_steps=8000
mkdir -p "$out/checkpoint_best"
cp runs/diffusion/strategic_lite/checkpoints/best/{state.pt,config.json,score.json} "$out/checkpoint_best/"
.venv/bin/python -m herd.io.ship "$out/checkpoint_best"
for low in strategic avoid; do
  run=$out/checkpoint_best; [ "$low" = avoid ] && run=experiments/diffusion_paths/checkpoint_best
  .venv/bin/python -m herd.bench.diffusion_paths --run "$run" --dataset "$data" --rooms 60 --per-room 5 --seed 3 \
    --checkpoint "$sam" --out "$out/paths_$low"
done
.venv/bin/python -m herd.train +experiment=diffusion trainer.dataset="$data" run.name=strategic_wide \
  "diffusion.kwargs.down_dims=[32,64,128]" trainer.total_steps=8000
.venv/bin/python -m herd.bench.diffusion_paths --run runs/diffusion/strategic_wide/checkpoints/best --dataset "$data" \
  --rooms 60 --per-room 5 --seed 3 --checkpoint "$sam" --out "$out/paths_wide"

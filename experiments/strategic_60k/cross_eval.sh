#!/usr/bin/env bash
# The lite-60k HeRD Q-networks (training seeds 0, 1, 2) under the strategic low level in place of their own
# (eval seed 1, 20 episodes per room, one process and thread each), then the table (cross_eval.md).
#   bash experiments/strategic_60k/cross_eval.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
export OMP_NUM_THREADS=1
for s in 0 1 2; do
  .venv/bin/python -m herd.evaluate experiments/tables_60k/runs/herd_seed$s/checkpoints/best --episodes 20 --seed 1 \
    --videos 0 --threads 1 --workers 1 --component diffusion=experiments/strategic_demos/checkpoint_best \
    --out experiments/strategic_60k/cross_eval/herd_seed${s}_q_strategic_low
done
.venv/bin/python experiments/strategic_60k/cross_eval.py > experiments/strategic_60k/cross_eval.md
cat experiments/strategic_60k/cross_eval.md

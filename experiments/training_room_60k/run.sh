#!/usr/bin/env bash
# HeRD trained in the reference's generalized training room as committed (env=small_mixed: 10 x 5 m,
# 10 boxes, the large layouts' obstacle rules) against the lite-60k HeRD rows trained in the paper's large
# rooms (experiments/tables_60k): is the training room why HeRD drives 1.7x the paper's distance in the
# small rooms (issue 20)? Training, as the lite-60k HeRD rows except the room (from the repository root):
#   C="trainer.total_steps=60000 run.eval_every=10000 run.eval_episodes=5 run.threads=1 run.progress_bar=false \
#      eval.log_videos=false eval.episodes=0 run.max_wall_minutes=80 run.collector=overlap run.compile=true"
#   D="policy.checkpoints.diffusion=experiments/diffusion_paths/checkpoint_best diffusion.sampler=ddim"
#   OMP_NUM_THREADS=1 python -m herd.train +experiment=herd env=small_mixed seed=0 $C $D   # again to resume
# Then ship it and evaluate its best checkpoint in the paper's four rooms on eval seeds 1 and 2, 20 episodes
# each (experiments/ship_and_evaluate.sh), then compare.py writes results.md:
#   bash experiments/training_room_60k/run.sh small_mixed_seed0=runs/herd/<its folder> [NAME=RUN_DIR ...]
set -euo pipefail
cd "$(dirname "$0")/../.."
exec bash experiments/ship_and_evaluate.sh experiments/training_room_60k "$@"

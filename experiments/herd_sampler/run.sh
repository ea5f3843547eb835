#!/usr/bin/env bash
# HeRD trained with the reference code's DDPM-15 sampler (the default since docs/low_level.md "Sampler"),
# against the lite-60k HeRD rows trained with DDIM-15 (experiments/tables_60k): does the sampler the paper's
# code ran explain part of the distance gap to the paper once the Q-network trains with it (issue 20)?
# Training, as the lite-60k HeRD rows except the sampler (from the repository root):
#   C="trainer.total_steps=60000 run.eval_every=10000 run.eval_episodes=5 run.threads=1 run.progress_bar=false \
#      eval.log_videos=false eval.episodes=0 run.max_wall_minutes=70 run.collector=overlap run.compile=true"
#   OMP_NUM_THREADS=1 python -m herd.train +experiment=herd seed=0 $C \
#     policy.checkpoints.diffusion=experiments/diffusion_paths/checkpoint_best          # diffusion.sampler=ddpm
# Then ship it and evaluate its best checkpoint on eval seeds 1 and 2, 20 episodes per room
# (experiments/ship_and_evaluate.sh), then compare.py writes results.md:
#   bash experiments/herd_sampler/run.sh ddpm_seed0=runs/herd/<its folder> [NAME=RUN_DIR ...]
set -euo pipefail
cd "$(dirname "$0")/../.."
exec bash experiments/ship_and_evaluate.sh experiments/herd_sampler "$@"

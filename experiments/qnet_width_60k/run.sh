#!/usr/bin/env bash
# HeRD with a wider lite Q-network (candidate A of experiments/qnet_lite_design.md: widths 32/64/64, a residual
# block per level; 230,480 parameters and 59.6 MFLOP per observation against the default's 119,408 and 15.0)
# against the lite-60k HeRD rows (experiments/tables_60k): does the Q-network's size explain part of HeRD's
# 1.36 to 1.69x the paper's distance (issue 20)? The paper's ResNet18 network takes 5 to 14 s per update on
# this CPU; this is the widest tried that trains here in a sitting. Training, as the lite-60k HeRD rows except
# the network (from the repository root):
#   C="trainer.total_steps=60000 run.eval_every=10000 run.eval_episodes=5 run.threads=1 run.progress_bar=false \
#      eval.log_videos=false eval.episodes=0 run.max_wall_minutes=92 run.collector=overlap run.compile=true"
#   D="policy.checkpoints.diffusion=experiments/diffusion_paths/checkpoint_best diffusion.sampler=ddim"
#   OMP_NUM_THREADS=1 python -m herd.train +experiment=herd seed=0 $C $D \
#     "qnet.kwargs.widths=[32,64,64]" "qnet.kwargs.blocks=[1,1,1]"                   # again to resume
# Then ship it and evaluate its best checkpoint in the paper's four rooms on eval seeds 1 and 2, 20 episodes
# each (experiments/ship_and_evaluate.sh), then compare.py writes results.md:
#   bash experiments/qnet_width_60k/run.sh wide_seed0=runs/herd/<its folder> [NAME=RUN_DIR ...]
set -euo pipefail
cd "$(dirname "$0")/../.."
exec bash experiments/ship_and_evaluate.sh experiments/qnet_width_60k "$@"

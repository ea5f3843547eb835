#!/usr/bin/env bash
# HeRD trained with the low level of experiments/strategic_demos (the lite diffusion model on 1,000 strategic
# drives to the lite-60k SAM's goals) on the lite-60k schedule, against the lite-60k HeRD rows (low level on
# the avoiding demonstrator's drives) and the SAM rows of experiments/tables_60k. Training, as those rows
# except the low level and the collector (from the repository root; two seeds side by side, one core each,
# so the synchronous collector; the same command again resumes):
#   C="trainer.total_steps=60000 run.eval_every=10000 run.eval_episodes=5 run.threads=1 run.progress_bar=false \
#      eval.log_videos=false eval.episodes=0 run.max_wall_minutes=75 run.collector=sync run.compile=true"
#   D="policy.checkpoints.diffusion=experiments/strategic_demos/checkpoint_best diffusion.sampler=ddim"
#   OMP_NUM_THREADS=1 python -m herd.train +experiment=herd seed=0 $C $D run.name=strategic_seed0 &
#   OMP_NUM_THREADS=1 python -m herd.train +experiment=herd seed=1 $C $D run.name=strategic_seed1 &
# Then ship them and evaluate each best checkpoint in the paper's four rooms on eval seeds 1 and 2, 20 episodes
# each (experiments/ship_and_evaluate.sh), then compare.py writes results.md:
#   bash experiments/strategic_60k/run.sh strategic_seed0=runs/herd/strategic_seed0 \
#     strategic_seed1=runs/herd/strategic_seed1
set -euo pipefail
cd "$(dirname "$0")/../.."
exec bash experiments/ship_and_evaluate.sh experiments/strategic_60k "$@"

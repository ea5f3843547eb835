#!/usr/bin/env bash
# Issue 20's factor runs: HeRD on a 10k-step schedule (1,000 uniform warm-up steps, then 10,000 learning
# steps; everything else the lite-20k schedule of experiments/tables_lite, whose first 10k steps the
# baseline rows reuse: a re-run of HeRD seed 0 at this code matched that run's logs step for step,
# runs/herd_rerun_seed0_to_5k). Two runs side by side, one torch thread each, on the 2-core CPU.
# Each factor is one override of +experiment=herd (or its named row), 2 training seeds:
set -euo pipefail
cd "$(dirname "$0")/../.."
C="trainer.total_steps=10000 run.eval_episodes=5 run.threads=1 run.collector=sync run.progress_bar=false eval.log_videos=false \
eval.episodes=0 run.max_wall_minutes=70 policy.checkpoints.diffusion=experiments/diffusion_paths/checkpoint_best diffusion.sampler=ddim"  # as the shipped runs (docs/low_level.md, "Sampler")
factor=${1:?usage: run.sh stall_penalty|small_mixed|odometry SEED}
seed=${2:?seed}
case $factor in
  stall_penalty) extra=(reward.non_movement_turn_deg=360) ;;  # = +experiment=herd_stall_penalty (beyond the paper)
  small_mixed) extra=(env=small_mixed) ;;  # the reference's training room as committed (10 x 5 m, 10 boxes)
  odometry) extra=(reward.distance=odometry) ;;  # the step penalty and discount charge the driven length
  *) echo "unknown factor $factor" >&2; exit 2 ;;
esac
# shellcheck disable=SC2086
OMP_NUM_THREADS=1 .venv/bin/python -m herd.train +experiment=herd seed="$seed" "${extra[@]}" $C
# no diffusion with the stall penalty (one seed, stopped at 10.2k steps after its 10k evaluation):
#   .venv/bin/python -m herd.train +experiment=no_diffusion seed=0 reward.non_movement_turn_deg=360 $C
# no diffusion with the lenient wall stop HeRD's rows use (seeds 0 and 1; C without the diffusion checkpoint):
#   .venv/bin/python -m herd.train +experiment=no_diffusion seed=0 env.controller.stop_rule=main $C
# no diffusion with the cumulative progress reward (seeds 0 and 1):
#   .venv/bin/python -m herd.train +experiment=no_diffusion seed=0 reward.progress=sum $C
# and the strict stop's seed 1 (seed 0 is the lite-20k run; this one was stopped at 16.4k steps):
#   .venv/bin/python -m herd.train +experiment=no_diffusion seed=1 trainer.total_steps=20000 run.eval_episodes=5 ...
# then: python experiments/herd_learning/summarize.py > experiments/herd_learning/factors.md

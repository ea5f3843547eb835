#!/usr/bin/env bash
# Tables I and II on the reference's schedule, "lite-60k" (issue 20, step 3): 1,000 uniform warm-up steps,
# then 60,000 env steps of Double DQN, one update per env step, a periodic evaluation every 10,000 steps of
# 5 episodes per layout on the held-out stream seed 1000 keeping checkpoints/best; the rest as the
# reference. Trained with the overlapped collector and torch.compile (run.collector=overlap
# run.compile=true: about 1.4x the synchronous loop's speed on this 2-core CPU, experiments/train_speed;
# the actor acts one update round behind the learner, the reference's ratio of updates kept).
# Training (from the repository root; a run resumes from its folder when started again):
#   C="trainer.total_steps=60000 run.eval_every=10000 run.eval_episodes=5 run.threads=1 run.progress_bar=false \
#      eval.log_videos=false eval.episodes=0 run.max_wall_minutes=128 run.collector=overlap run.compile=true"
#   D="policy.checkpoints.diffusion=experiments/diffusion_paths/checkpoint_best diffusion.sampler=ddim"
#     # the shipped lite low level, with the sampler every row here trained with (the default was ddim until
#     # docs/low_level.md "Sampler" made it the reference code's ddpm; keep ddim so that the rows compare)
#   OMP_NUM_THREADS=1 python -m herd.train +experiment=herd seed=0 $C $D        # Table I, HeRD
#   OMP_NUM_THREADS=1 python -m herd.train +experiment=cumulative_progress seed=0 $C $D   # Table II rows: also
#     no_diffusion, only_diffusion, no_step_penalty
#   OMP_NUM_THREADS=1 nice -n 19 python -m herd.train +experiment=sam env=large_columns seed=0 $C run.collector=sync
#     # Table I, SAM per room (as run here: synchronous, in the core time an overlapped run leaves idle)
# Then ship and evaluate (eval seeds 1 and 2, 20 episodes per environment, side by side, one thread each):
#   bash experiments/tables_60k/run.sh herd_seed0=runs/herd/<its folder> [NAME=RUN_DIR ...]
set -euo pipefail
cd "$(dirname "$0")/../.."
out=experiments/tables_60k
for pair in "$@"; do
  name=${pair%%=*}; src=${pair#*=}
  steps=$(basename "$(ls -d "$src"/checkpoints/step_* | tail -n 1)" | sed 's/step_0*//')
  echo "$name: last checkpoint at step $steps of 61000 ($src)"  # wall_clock.json: the step the logs reached
  bash experiments/ship_run.sh "$src" "$out/runs/$name" "$name"
  echo "$steps" > "$out/runs/$name/trained_steps.txt"
done
copies=("$out"/runs/*/)  # this sitting's copies and those committed from earlier ones
# curves: every row trained on large_mixed (SAM trains one room per run: its curves would mix 10 and 20 boxes)
bash experiments/tables_two_seeds.sh "$out" herd,cumulative_progress,no_diffusion,only_diffusion,no_step_penalty \
  "${copies[@]}"
.venv/bin/python -m herd.evaluation.targets "$out"/tables_seed{1,2} --out "$out/targets.md"

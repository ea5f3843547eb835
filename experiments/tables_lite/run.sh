#!/usr/bin/env bash
# Tables I and II at lite scale (issue 12), on the shortened schedule "lite-20k": 1,000 uniform warm-up
# steps, then 20,000 env steps of Double DQN (the reference runs 60,000; this 2-core CPU does 4-9 steps/s
# on the large rooms), a periodic evaluation every 5,000 steps of 5 episodes per layout on the held-out
# stream seed 1000 keeping checkpoints/best, the rest as the reference. Every row has this schedule.
# Training (from the repository root; each resumes from its run folder when started again):
#   C="trainer.total_steps=20000 run.eval_episodes=5 run.threads=1 run.collector=sync run.progress_bar=false eval.log_videos=false \
#      eval.episodes=0 run.max_wall_minutes=110"          # eval.episodes=0: the tables below evaluate `best`
#   D="policy.checkpoints.diffusion=experiments/diffusion_paths/checkpoint_best diffusion.sampler=ddim"  # as run
#   for env in small_empty small_columns large_columns large_divider; do
#     python -m herd.train +experiment=sam env=$env seed=0 $C; done                # Table I, SAM
#   python -m herd.train +experiment=herd seed=0 $C $D                              # Table I, HeRD (large_mixed)
#   python -m herd.train +experiment=no_diffusion seed=0 $C                         # Table II
#   python -m herd.train +experiment=only_diffusion seed=0 $C $D                    # Table II
#   python -m herd.train +experiment=cumulative_progress seed=0 $C $D               # Table II
#   python -m herd.train +experiment=no_step_penalty seed=0 $C $D                   # Table II
#   (and seed=1, ...: every option above but seed is outside the run folder's name or the same for all)
# Then: bash experiments/tables_lite/run.sh RUNS_ROOT
# copies each lite-20k run's best checkpoint (no replay buffer), logs and overrides here and records its
# wall-clock (experiments/ship_run.sh; `herd.evaluation.wall_clock` sums its speed log, so every resumed
# leg counts, periodic evaluations included), and writes the tables on
# evaluation seeds 1 (the reference's) and 2 from the copies, with one GIF per environment and policy, and
# targets.md (`herd.evaluation.targets`: where both stand against the targets).
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=${1:-runs}
out=experiments/tables_lite
for src in "$runs"/*/+experiment=*trainer.total_steps=20000*; do
  [ -d "$src/checkpoints/best" ] || continue
  steps=$(basename "$(ls -d "$src"/checkpoints/step_* | tail -n 1)" | sed 's/step_0*//')
  if [ "$steps" -lt 21000 ]; then echo "skipped, still training (step $steps of 21000): $src"; continue; fi
  name=$(basename "$(dirname "$src")")_$(basename "$src" | sed -n 's/.*env=\([a-z_]*\).*/\1_/p')seed$(basename "$src" | sed 's/.*seed=\([0-9]*\).*/\1/')
  bash experiments/ship_run.sh "$src" "$out/runs/$name" "$name"
done
copies=("$out"/runs/*/)  # this sitting's copies and those committed from earlier ones
bash experiments/tables_two_seeds.sh "$out" herd,no_diffusion "${copies[@]}"
# HeRD beside SAM on the first test room (eval seed 1: both drove the same room) of the two environments the
# README's figure shows: one small GIF per figure panel
for env in small_empty large_columns; do
  sam=$(ls "$out"/runs/sam_${env}_seed0/eval/best_step_????????/videos/*_${env}_ep00.gif 2>/dev/null | head -n 1 || true)
  herd=$(ls "$out"/runs/herd_seed0/eval/best_step_????????/videos/*_${env}_ep00.gif 2>/dev/null | head -n 1 || true)
  if [ -n "$sam" ] && [ -n "$herd" ]; then
    .venv/bin/python -m herd.evaluation.side_by_side "$sam" "$herd" --labels SAM HeRD --out "$out/videos/${env}_sam_vs_herd.gif"
  fi
done
# where both tables stand against the targets, derived from their CSVs
.venv/bin/python -m herd.evaluation.targets "$out"/tables_seed{1,2} --out "$out/targets.md"

#!/usr/bin/env bash
# First comparison (issue 11): HeRD vs SAM at lite scale on small_empty, on the same 20 seeded rooms.
# Both HeRD and the no-diffusion ablation are fine-tuned from the shipped SAM checkpoint for the same
# 8,000 steps (after 500 warm-up steps with the SAM policy at epsilon 0.1, trainer.warmup=policy), so the
# diffusion low level (and its stop rule, reference: main with diffusion, paper without) is the only difference
# between those two; SAM itself is the shipped seed-0 checkpoint (experiments/sam_small_empty/).
# Training (from the repository root; each resumes from its run folder when started again):
#   COMMON="env=small_empty trainer.init_qnet=experiments/sam_small_empty/seed0/checkpoint_best \
#     trainer.eps_init=0.1 trainer.warmup=policy trainer.learning_starts=500 trainer.eps_steps=3000 trainer.total_steps=8000 \
#     run.eval_every=2000 run.eval_episodes=10 eval.layouts=[small_empty] eval.episodes=20 eval.videos=1 \
#     run.threads=1 run.collector=sync run.progress_bar=false run.max_wall_minutes=80"
#   python -m herd.train +experiment=herd $COMMON policy.checkpoints.diffusion=experiments/diffusion_paths/checkpoint_best diffusion.sampler=ddim  # as run
#   python -m herd.train +experiment=no_diffusion $COMMON
# Then: bash experiments/herd_small_empty/run.sh RUNS_ROOT   (copies the runs' best checkpoints and logs here,
# without replay buffers, and writes the tables and the curves from the copies)
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=${1:-runs}
out=experiments/herd_small_empty
for exp in herd no_diffusion; do
  src=$(ls -d "$runs/$exp"/+experiment=$exp,env=small_empty,* | head -n 1)
  rm -rf "$out/$exp"; mkdir -p "$out/$exp/checkpoints/best"
  cp "$src/checkpoints/best/"{state.pt,config.json,score.json} "$out/$exp/checkpoints/best/"
  cp -r "$src/logs" "$out/$exp/logs"
  rm -rf "$out/$exp/logs/"*/videos  # the CSV logger's raw video tensors (50 MB each); the GIFs are in eval/
  cp "$src/.hydra/overrides.yaml" "$out/$exp/overrides.yaml"
done
for seed in 1 2; do  # the reference's evaluation seed, and a second set of rooms
  .venv/bin/python -m herd.tables experiments/sam_small_empty/seed0/checkpoint_best "$out/herd" "$out/no_diffusion" \
    --out "$out/tables_seed$seed" --layouts small_empty --episodes 20 --seed "$seed" --videos 1 \
    --curves herd,no_diffusion --no-progress
done

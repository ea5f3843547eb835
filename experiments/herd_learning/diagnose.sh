#!/usr/bin/env bash
# Greedy episodes of each lite-20k best checkpoint in LargeColumns with the per-term diagnostics (issue 20).
set -euo pipefail
cd "$(dirname "$0")/../.."
mkdir -p experiments/herd_learning/diagnostics
for r in herd_seed0 herd_seed1 cumulative_progress_seed0 only_diffusion_seed0 no_step_penalty_seed0 \
  no_diffusion_seed0 sam_large_columns_seed0; do
  out=$(mktemp -d)
  best="experiments/tables_lite/runs/$r/checkpoints/best"
  if [ ! -f "$best/state.pt" ]; then  # a network that left the tree (tables_lite/README.md): read it from git history
    git archive 77658ec "$best" | tar -x -C "$out"
    best="$out/$best"
  fi
  .venv/bin/python -m herd.evaluate "$best" --layout large_columns \
    --episodes 5 --videos 0 --threads 1 --out "$out/eval"
  cp "$out/eval/episodes.csv" "experiments/herd_learning/diagnostics/${r}_large_columns.csv"
done
.venv/bin/python experiments/herd_learning/diagnose.py > experiments/herd_learning/diagnostics.md

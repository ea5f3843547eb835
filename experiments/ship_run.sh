#!/usr/bin/env bash
# Copies one finished run into the repository, small: its best checkpoint slimmed by herd.io.ship (no
# replay buffer, optimizer or RNG), its CSV logs (without the logger's raw video tensors), its overrides,
# the evaluations of `best` already run (herd.tables reuses them) and its wall-clock.
# Usage (from the repository root): bash experiments/ship_run.sh RUN_DIR DEST_DIR NAME
set -euo pipefail
src=${1:?run folder}; dst=${2:?destination}; name=${3:?name}
[ -d "$src/checkpoints/best" ] || { echo "no checkpoints/best in $src" >&2; exit 1; }
# a copy of this same checkpoint keeps its evaluations; another one starts clean
if ! cmp -s "$src/checkpoints/best/score.json" "$dst/checkpoints/best/score.json"; then rm -rf "$dst"; fi
rm -rf "$dst/logs"; mkdir -p "$dst/checkpoints/best"
cp "$src/checkpoints/best/"{state.pt,config.json,score.json} "$dst/checkpoints/best/"
.venv/bin/python -m herd.io.ship "$dst/checkpoints/best"  # what evaluation reads, no optimizer or RNG
cp -r "$src/logs" "$dst/logs"
rm -rf "$dst/logs/"*/videos  # the CSV logger's raw video tensors (50 MB each); the GIFs are in eval/
cp "$src/.hydra/overrides.yaml" "$dst/overrides.yaml"
mkdir -p "$dst/eval"
for held in "$src"/eval/best_step_*; do
  if [ -f "$held/summary.json" ]; then cp -r "$held" "$dst/eval/"; fi
done
.venv/bin/python -m herd.evaluation.wall_clock "$src" --name "$name" --out "$dst/wall_clock.json"

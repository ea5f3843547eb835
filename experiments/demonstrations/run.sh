#!/usr/bin/env bash
# A 1,000-episode scripted collection in large_empty and what the diffusion trainer gets from it.
# Usage: bash experiments/demonstrations/run.sh [DATASET_DIR]   (writes experiments/demonstrations/results.md)
set -euo pipefail
cd "$(dirname "$0")/../.."
data=${1:-/tmp/herd_demos_1000}
out=experiments/demonstrations
rm -rf "$data"
start=$(date +%s.%N)
.venv/bin/python -m herd.collect demonstrator=scripted episodes=1000 out="$data" seed=0 progress_bar=false \
  | tee "$out/collect_output.txt"
end=$(date +%s.%N)
.venv/bin/python - "$data" "$start" "$end" > "$out/results.md" <<'PY'
import json, sys
from herd.data import DemoDataset
from herd.data.storage import DemoStorage
path, start, end = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
storage = DemoStorage.open(path)
train, val = DemoDataset(path, split="train"), DemoDataset(path, split="val")
capped = DemoDataset(path, split="train", max_train_episodes=90)
points = storage.read(["num_points"])["num_points"]
print("| item | value |")
print("|---|---|")
print(f"| demonstrations kept | {len(points)} of 1000 drives |")
print(f"| recorded points per demonstration | mean {float(points.float().mean()):.1f}, min {int(points.min())}, max {int(points.max())} |")
print(f"| training samples after suffix augmentation (train / val) | {len(train)} / {len(val)} (paper: about 13,500) |")
print(f"| with the reference cap max_train_episodes=90 | {len(capped)} training samples |")
print(f"| wall time of the collection command (start-up included) | {end - start:.0f} s |")
PY
cat "$out/results.md"

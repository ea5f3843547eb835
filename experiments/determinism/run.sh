#!/usr/bin/env bash
# Is training reproducible from run to run? The same short SAM run (200 steps, 150 of them learning),
# four times in fresh processes: twice with run.threads=1 and twice with run.threads=2; then the final
# Q-network weights and the evaluation tables are compared. Usage: bash experiments/determinism/run.sh [WORK_DIR]
set -euo pipefail
cd "$(dirname "$0")/../.."
work=${1:-/tmp/herd_determinism}
out=experiments/determinism
rm -rf "$work"; mkdir -p "$work"
args=(+experiment=sam env=small_empty name=determinism trainer.total_steps=150 trainer.learning_starts=50
      run.eval_every=0 eval.episodes=3 eval.videos=0 run.progress_bar=false logger=none)
for tag in threads1_a threads1_b threads2_a threads2_b; do
  threads=${tag:7:1}
  start=$(date +%s)
  .venv/bin/python -m herd.train "${args[@]}" run.threads=$threads run.collector=sync hydra.run.dir="$work/$tag" > "$work/$tag.log" 2>&1
  echo "$tag: $(( $(date +%s) - start )) s" >> "$work/times.txt"
done
.venv/bin/python - "$work" > "$out/results.md" <<'PY'
import hashlib, json, sys
from pathlib import Path
import torch
work = Path(sys.argv[1])
rows = []
for tag in ("threads1_a", "threads1_b", "threads2_a", "threads2_b"):
    folder = next((work / tag / "checkpoints").glob("step_*"))
    state = torch.load(folder / "state.pt", weights_only=True)
    digest = hashlib.sha1(b"".join(t.numpy().tobytes() for t in state["qnet"].values())).hexdigest()[:12]
    summary = json.loads(next((work / tag / "eval").glob("step_*/summary.json")).read_text())
    s = summary["dqn"]["small_empty"]
    rows.append(f"| {tag} | {folder.name} | {digest} | {s['boxes_mean']:.2f} ± {s['boxes_std']:.2f} | {s['distance_mean']:.1f} |")
print("| run | checkpoint | qnet weights sha1 | boxes (3 test episodes) | distance (m) |")
print("|---|---|---|---|---|")
print("\n".join(rows))
print()
print("Wall time per run:", "; ".join((work / "times.txt").read_text().split("\n")).strip("; "))
PY
cat "$out/results.md"

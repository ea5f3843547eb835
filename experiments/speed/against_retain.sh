#!/usr/bin/env bash
# The update and HeRD training against c9ed12a once freed memory stays in the process (herd.io.allocator,
# run.retain_freed_memory, this tree's default): against.sh's update and train commands, into
# against_retain.jsonl and tables_retain.md.
#   bash experiments/speed/against_retain.sh      # nothing else on the cores (about 12 min)
set -euo pipefail
cd "$(dirname "$0")/../.."
out=experiments/speed/against_retain.jsonl
py=.venv/bin/python
against() { $py -m herd.bench.against "${BASE:-c9ed12a}" --json "$@" | sed "s/^{/{\"section\": \"$section\", /" >> "$out"; }
D="policy.checkpoints.diffusion=$PWD/experiments/diffusion_paths/checkpoint_best diffusion.sampler=ddim"
section=update
for also in "" "--also=--bf16 --also=--channels-last"; do
  # shellcheck disable=SC2086
  against --rounds 4 $also -- herd.bench.dqn --qnet lite --batch-size 32 --iters 60 --warmup 10 --threads 1 --json
done
section=train
for also in "" "--also=run.bf16=true --also=run.channels_last=true"; do
  # shellcheck disable=SC2086
  against --rounds 2 $also -- herd.bench.train +experiment=herd $D --steps 200 --json
done
$py experiments/speed/table.py "$out" > experiments/speed/tables_retain.md
cat experiments/speed/tables_retain.md

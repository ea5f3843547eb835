#!/usr/bin/env bash
# Training throughput (issue "Training throughput"): the landed loop of commit e3a6fb3 beside this tree,
# on the same machine in one sitting, nothing else running. Every record is one JSON line in results.jsonl;
# summarize.py turns them into README.md's tables. Two rounds, configurations interleaved, so a slow spell of
# the machine hits every configuration alike.
#   bash experiments/train_speed/run.sh            (about 20 minutes on the 2-core machine)
set -euo pipefail
cd "$(dirname "$0")/../.."
out=experiments/train_speed
py=$PWD/.venv/bin/python
landed=${LANDED:-/tmp/herd-landed}
if [ ! -d "$landed" ]; then git worktree add -f "$landed" e3a6fb3 >/dev/null; fi
# the landed tree gets this tree's benchmark harness only (it has no herd.bench.train), nothing else
cp herd/bench/train.py herd/bench/cli.py "$landed/herd/bench/"
mkdir -p "$landed/herd/io" && cp herd/io/__init__.py herd/io/threads.py "$landed/herd/io/"  # its --threads
cp herd/training/step_profile.py "$landed/herd/training/"
lscpu | grep -E "Model name|^CPU\(s\)|Flags" > "$out/machine.txt"
D="policy.checkpoints.diffusion=$PWD/experiments/diffusion_paths/checkpoint_best diffusion.sampler=ddim"  # as measured
STEPS=${STEPS:-200}
: > "$out/results.jsonl"
tag() { sed "s/^{/{\"tree\": \"$1\", /" >> "$out/results.jsonl"; }
landed_py() { (cd "$landed" && PYTHONPATH="$landed" "$py" "$@"); }
micro() {  # the update and the path sample alone
  for threads in 1 2; do
    landed_py -m herd.bench.dqn --qnet lite --batch-size 32 --iters 40 --threads $threads --json | tag landed
    $py -m herd.bench.dqn --qnet lite --batch-size 32 --iters 40 --threads $threads --json | tag now
  done
  $py -m herd.bench.dqn --qnet lite --batch-size 32 --iters 40 --threads 1 --compile --json 2>/dev/null | tag now
  landed_py -m herd.bench.diffusion --preset lite --batch-size 1 --threads 1 --iters 60 --train-iters 0 --json | tag landed
  $py -m herd.bench.diffusion --preset lite --batch-size 1 --threads 1 --iters 60 --train-iters 0 --json | tag now
  $py -m herd.bench.diffusion --preset lite --batch-size 1 --threads 1 --iters 60 --train-iters 0 --compile --json \
    2>/dev/null | tag now
}
loops() {  # the real training loop: landed at 1 and 2 threads, this tree's sync at 2, overlap, overlap + compile
  for exp in "+experiment=sam env=small_empty" "+experiment=herd $D"; do
    for t in 1 2; do
      landed_py -m herd.bench.train $exp --steps "$STEPS" --threads $t --json 2>/dev/null | grep '^{' | tag landed
    done
    $py -m herd.bench.train $exp --steps "$STEPS" --threads 2 --json 2>/dev/null | grep '^{' | tag now
    $py -m herd.bench.train $exp run.collector=overlap --steps "$STEPS" --threads 1 --json 2>/dev/null | grep '^{' | tag now
    $py -m herd.bench.train $exp run.collector=overlap run.compile=true --steps "$STEPS" --threads 1 --json 2>/dev/null \
      | grep '^{' | tag now
  done
}
for round in 1 2; do micro; loops; done
$py "$out/summarize.py" "$out/results.jsonl" > "$out/tables.md"
cat "$out/tables.md"

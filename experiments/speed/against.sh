#!/usr/bin/env bash
# The speed targets, each measured against commit c9ed12a side by side in one run (herd.bench.against: the
# commit's worktree and this tree, interleaved, alternating which goes first). One JSON line per
# comparison in against.jsonl; table.py turns them into README.md's tables. Sections:
#   update  the lite Double DQN update at batch 32, one thread: the commit's float32 against this tree's
#           float32, channels-last, bf16 and both (about 5 min)
#   train   HeRD training env steps/s, each tree's default, and this tree with the cheaper update (about 10 min)
#   eval    herd.evaluate of the shipped HeRD checkpoint, four rooms x 20 episodes, each tree's default
#           (the commit: serial; this tree: one worker per core), rows compared (about 10 min)
#   world   the world's decision steps/s per layout (herd.bench.env), beside Bench-NPIN's env (about 5 min)
#   bash experiments/speed/against.sh update train eval world      # nothing else on the cores
set -euo pipefail
cd "$(dirname "$0")/../.."
base=${BASE:-c9ed12a}
out=${OUT:-experiments/speed/against.jsonl}  # OUT=... TABLES=... for a second sample
tables=${TABLES:-experiments/speed/tables.md}
py=.venv/bin/python
against() { $py -m herd.bench.against "$base" --json "$@" | sed "s/^{/{\"section\": \"$section\", /" >> "$out"; }
D="policy.checkpoints.diffusion=$PWD/experiments/diffusion_paths/checkpoint_best diffusion.sampler=ddim"
HERD=experiments/tables_60k/runs/herd_seed0/checkpoints/best
lscpu | grep -E "Model name|^CPU\(s\)|Flags" > experiments/speed/machine.txt
for section in "$@"; do
  case "$section" in
    update)
      for also in "" "--also=--channels-last" "--also=--bf16" "--also=--bf16 --also=--channels-last"; do
        # shellcheck disable=SC2086
        against --rounds 3 $also -- herd.bench.dqn --qnet lite --batch-size 32 --iters 60 --warmup 10 --threads 1 --json
      done ;;
    train)
      # shellcheck disable=SC2086
      against --rounds 2 -- herd.bench.train +experiment=herd $D --steps 200 --json
      # shellcheck disable=SC2086
      against --rounds 2 --also=run.bf16=true --also=run.channels_last=true -- \
        herd.bench.train +experiment=herd $D --steps 200 --json ;;
    eval)
      against --rounds 1 --file episodes.csv -- herd.evaluate "$HERD" --episodes 20 --seed 1 --videos 0 --out "{out}" ;;
    world)
      for layout in small_empty small_columns large_columns large_divider; do
        ref=${HERD_REFERENCE:-../shared/bench/run-reference}
        "$ref" --layout "$layout" --steps 300 --seed 0 | sed "s/^{/{\"section\": \"reference\", /" >> "$out"
        against --rounds 2 -- herd.bench.env --layout "$layout" --steps 300 --seed 0 --impl world --json
      done ;;
    *) echo "unknown section $section (update, train, eval, world)" >&2; exit 2 ;;
  esac
done
$py experiments/speed/table.py "$out" > "$tables"
cat "$tables"

#!/usr/bin/env bash
# The scripted demonstrator against the plain shortest path, paired from the same world state, in
# large_empty (20 boxes, 10 x 10 m, inactivity off). One run after the other (2 CPU cores).
#   bash experiments/demonstrator/run.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
out=experiments/demonstrator
bench=(.venv/bin/python -m herd.bench.demonstrator --demos 500 --seed 0)
# the headline: heuristic goals (no HeRD large-room checkpoint exists yet), 5 goals in turn per room
"${bench[@]}" --per-room 5 --out "$out/heuristic_goals"
# goals from a trained spatial Q policy, epsilon 0.1 (SAM trained in small_empty: the only checkpoint)
"${bench[@]}" --per-room 5 --checkpoint experiments/sam_small_empty/seed0/checkpoint_best --out "$out/sam_goals"
# nudging on / off, one goal per fresh room (so both see the same rooms and goals)
"${bench[@]}" --per-room 1 --pictures 0 --out "$out/fresh_rooms"
"${bench[@]}" --per-room 1 --pictures 0 --set nudge_weight=3.0 --out "$out/fresh_rooms_no_nudge"

#!/usr/bin/env bash
# The lite-60k HeRD seed-0 best checkpoint under other low levels (issue 20: where its distance goes), eval
# seed 1, 20 episodes per room, one thread each; then the table (cross_eval.md). The same Q-network picks
# every goal; only the path to it changes. The SAM row is experiments/sam_small_empty's seed-0 best
# checkpoint on its own room, for the shortest-path policy's collision and stall shares.
#   bash experiments/tables_60k/cross_eval.sh
# The last two evaluations put only diffusion seed 0's Q-network under HeRD's routing (its own is in its eval/).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=experiments/tables_60k/cross_eval
ck=experiments/tables_60k/runs/herd_seed0/checkpoints/best
E=(--episodes 20 --seed 1 --videos 0 --threads 1 --overwrite)
export OMP_NUM_THREADS=1
py=.venv/bin/python
$py -m herd.evaluate $ck "${E[@]}" --set diffusion.sampler=ddpm --out $out/ddpm
$py -m herd.evaluate $ck "${E[@]}" --policy-type q_diffusion --out $out/only_diffusion
$py -m herd.evaluate $ck "${E[@]}" --policy-type spatial_q --set env.low_level=spfa --out $out/shortest_path
$py -m herd.evaluate experiments/sam_small_empty/seed0/checkpoint_best "${E[@]}" --out $out/sam_small_empty_seed0
od=experiments/tables_60k/runs/only_diffusion_seed0/checkpoints/best  # only diffusion's Q under HeRD's routing
H=(--policy-type herd --set env.low_level=herd)
$py -m herd.evaluate $od "${E[@]}" "${H[@]}" --layout small_empty --layout small_columns --out $out/only_diffusion_q_herd_small
$py -m herd.evaluate $od "${E[@]}" "${H[@]}" --layout large_columns --layout large_divider --out $out/only_diffusion_q_herd_large
$py experiments/tables_60k/cross_eval.py > experiments/tables_60k/cross_eval.md
cat experiments/tables_60k/cross_eval.md

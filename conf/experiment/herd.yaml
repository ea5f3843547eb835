# @package _global_
# HeRD's high level: one policy trained on random large_columns / large_divider rooms with the max-box
# progress reward and the step-distance penalty, evaluated on the paper's four environments.
# The diffusion low level joins when that issue lands (env.low_level=herd); use qnet=paper on a GPU.
defaults:
  - override /env: large_mixed
  - override /reward: herd

name: herd
env:
  low_level: spfa
  controller:
    stop_rule: main  # the paper-era code left its stricter wall stop off whenever the diffusion low level ran
eval:
  layouts: [small_empty, small_columns, large_columns, large_divider]

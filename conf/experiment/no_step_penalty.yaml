# @package _global_
# Ablation (paper Table II): HeRD without the step-distance penalty.
defaults:
  - herd
  - _self_

name: no_step_penalty
reward:
  step_distance_penalty: false

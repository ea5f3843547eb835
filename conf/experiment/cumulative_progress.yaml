# @package _global_
# Ablation (paper Table II): HeRD with SAM's cumulative progress reward (every box's progress, summed)
# in place of the max-box progress.
defaults:
  - herd
  - _self_

name: cumulative_progress
reward:
  progress: sum

# @package _global_
# Ablation (paper Table II): HeRD's high level and reward, the shortest path as the only low level.
defaults:
  - _herd_base
  - _self_

name: no_diffusion
env:
  low_level: spfa
  controller:
    stop_rule: paper  # the paper-era code stopped at wall contact whenever the diffusion low level was off

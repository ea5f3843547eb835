# @package _global_
# Ablation (paper Table II): every step's path is a diffusion path, pushes included (no box-in-path test).
defaults:
  - herd
  - _self_

name: only_diffusion
env:
  low_level: diffusion
policy:
  type: q_diffusion

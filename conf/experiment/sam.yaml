# @package _global_
# The Spatial Action Maps baseline per environment: cumulative progress reward, shortest-path low level.
# python -m herd.train +experiment=sam env=small_columns
defaults:
  - override /reward: sam

name: sam
env:
  low_level: spfa
  controller:
    stop_rule: paper  # the paper's SAM numbers come from the paper-era code, which stops at wall contact
eval:
  layouts: ["${env.layout}"]

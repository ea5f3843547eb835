# HeRD reward (reference §7): progress of the box that moved most, minus 0.2 / 8 per metre driven.
defaults:
  - sam
  - _self_

progress: max
step_distance_penalty: true  # -(alpha / step_distance_beta) * robot_distance, beta from sam.yaml

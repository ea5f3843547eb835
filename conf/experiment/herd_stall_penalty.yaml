# @package _global_
# Beyond the paper (issue 20, experiments/herd_learning): HeRD with turning in place charged as
# non-movement. In the reference a goal inside the controller's 0.6 m arrival radius turns the robot in
# place: chord distance about 0, so no step penalty, a discount of 1, and no non-movement penalty (the
# turn exceeds 0.05 degrees), a free step that the max-box reward and the step penalty make attractive.
# Here a step that drives less than reward.non_movement_dist (5 cm) costs reward.non_movement (-0.25)
# however far it turns.
defaults:
  - herd
  - _self_

name: herd_stall_penalty
reward:
  non_movement_turn_deg: 360.0

# @package _global_
# What HeRD and every ablation share (paper §III-IV): one high-level policy trained on random
# large_columns / large_divider rooms with the max-box progress reward and the step-distance penalty,
# evaluated on the paper's four rooms. The low level and the policy type are set by each experiment.
defaults:
  - /diffusion: lite  # which diffusion network a checkpoint must hold, and the sampler options used
  - override /env: large_mixed
  - override /reward: herd

eval:
  layouts: [small_empty, small_columns, large_columns, large_divider]

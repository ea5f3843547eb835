# Double DQN over the spatial action map; defaults are the reference's (HERD_REFERENCE.md §8).
total_steps: 60000  # env steps after the warm-up (the reference runs total + learning_starts)
learning_starts: 1000  # uniform random actions before learning starts
batch_size: 32
buffer_size: 10000
updates_per_step: 1
frames_per_batch: 1  # env steps collected between update rounds (1: the reference's one update per step)
gamma: 0.99  # discount per ministep: gamma ** (robot_distance / 2.5)
eps_init: 1.0
eps_end: 0.01
eps_steps: 6000  # linear annealing after the warm-up
target_update_every: 1000  # updates between hard target copies
lr: 0.01
momentum: 0.9
weight_decay: 0.0001
grad_clip: 10.0
threads: 0  # torch CPU threads (0: torch's default; 1 is steadier when other jobs share the cores)
num_envs: 1  # > 1: a ParallelEnv of that many workers
checkpoint_every: 6000  # env steps
log_every: 100  # env steps
# Periodic greedy evaluation on eval.layouts, at the first episode end after each `eval_every` env steps
# (0: off); each improvement (more boxes, then less distance) is written to checkpoints/best/.
eval_every: 5000
eval_episodes: 10  # greedy episodes per layout in each periodic evaluation
eval_seed: 1000  # stream seed of the periodic evaluation: held out from the test seed eval.seed
progress_bar: true
channels_last: false  # CUDA only
bf16: false  # autocast the Q-network's forward passes and the loss in bfloat16 (for CUDA; CPU runs it, slowly)
max_wall_minutes: 0  # > 0: checkpoint and stop after this many minutes (resume by running again)

# Double DQN over the spatial action map; defaults are the reference's (reference §8, docs/reference.md).
name: dqn  # herd.training.registry: the trainer python -m herd.train runs
total_steps: 60000  # env steps after the warm-up (the reference runs total + learning_starts)
learning_starts: 1000  # env steps collected before learning starts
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
init_qnet: ""  # a run or checkpoint folder: a fresh run starts from its Q-network (fine-tuning, e.g. HeRD from SAM)
warmup: uniform  # uniform: random pixels in the warm-up (reference); policy: epsilon-greedy at eps_init (fine-tuning from init_qnet)

# Run infrastructure, shared by every trainer (schema: herd/training/settings.py RunSettings).
threads: auto  # torch CPU threads: auto (one per process, steady when jobs share the cores), N, or 0 (torch's default)
num_envs: 1  # > 1: a ParallelEnv of that many workers
checkpoint_every: 6000  # env steps
log_every: 100  # env steps
# Periodic greedy evaluation on eval.layouts, at the first episode end after each `eval_every` env steps
# (0: off); each improvement (more boxes, then less distance) is written to checkpoints/best/.
eval_every: 5000
eval_episodes: 10  # greedy episodes per layout in each periodic evaluation
eval_seed: 1000  # stream seed of the periodic evaluation: held out from the test seed eval.seed
progress_bar: true
# The cheaper update (experiments/speed/README.md): channels-last (NHWC) Q-network weights and input, and
# bfloat16 autocast of the update's forward passes and loss (backward and SGD step stay float32). Off by
# default: the paper's float32 arithmetic, bit-identical to earlier runs. On a CPU with avx512_bf16 both
# together ran the lite update at batch 32 in about 0.7x the time and learned within the training seeds'
# spread (experiments/speed/update_learning.md); where the CPU lacks bf16 instructions bf16 is slower.
channels_last: false
bf16: false
# sync: collect a step, then learn, in one process (bit-identical run to run). overlap: the Double DQN
# updates of step k run in a learner process while step k+1 is collected, the actor's weights one update
# round behind (herd/training/overlap.py; bit-identical run to run, not to sync), one torch thread each
# unless run.threads says otherwise. auto: overlap on two or more cores for runs of 1,000+ steps, else sync;
# a resumed run keeps the collector it started with (herd/training/collector_choice.py)
collector: auto
learner_threads: 0  # overlap: torch threads of the learner process (0: run.threads)
retain_freed_memory: true  # glibc keeps freed blocks: no page faults per update, same numbers (herd.io.allocator)
# torch.compile the Q-network (the update) and, with one env, the diffusion low level's sampler: faster
# steps after a one-time compile (about 5 min the first time on a machine, then cached by inductor);
# float-tolerance, not bit-for-bit, equal to eager (experiments/train_speed)
compile: false
name: null  # the run folder's name (null: made from the overrides; a finished run given more steps trains on)
max_wall_minutes: 0  # > 0: checkpoint and stop after this many minutes (resume by running again)

# python -m herd.collect demonstrator=strategic checkpoint=RUN episodes=1000 out=<dir> seed=0
# One episode is one drive to one goal; kept drives (3 to 32 recorded points, goal reached) are appended
# to the dataset at `out` (created if missing). Same seed into an empty out: the same dataset.
defaults:
  - env: large_empty  # the demonstration room (reference §11): 10 x 10 m, 20 boxes
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

demonstrator: scripted  # herd.collect.DEMONSTRATORS: scripted (alias avoid) | strategic | teleop (the teleop extra)
settings: {}  # keyword arguments of the demonstrator, recorded in the dataset (e.g. +settings.NAME=VALUE)
episodes: 1000  # drives attempted
out: ???  # dataset folder: created if missing, appended to if it holds a dataset
seed: 0  # seeds the rooms and the goal source; an append draws from (seed, demonstrations already stored)
checkpoint: null  # a Q-policy checkpoint folder that picks the goals (epsilon-greedy); null: heuristic goals
epsilon: 0.1  # reference: random goals 10 % of the time when a checkpoint picks them
overhead: false  # also store the overhead channel (96 x 96 uint8) at each recorded point
keep_unreached: false  # store drives that ended without reaching the goal (their last point is still the goal)
drives_per_reset: 50  # a fresh room after this many drives (null: only when the room's episode ends)
chunk_size: 256  # demonstrations per memmap chunk on disk
progress_bar: true
threads: auto  # torch CPU threads: auto (one per process), N, or 0 (torch's default)

env:
  inactivity_cutoff: 10000  # reference demonstration setting: a room is not ended for inactivity

hydra:
  output_subdir: null  # no .hydra/ folder: the dataset records its own settings
  run:
    dir: .
  job:
    chdir: false

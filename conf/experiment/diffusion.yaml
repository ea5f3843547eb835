# @package _global_
# The diffusion low level alone, trained on demonstrations (python -m herd.collect out=data/demos):
#   python -m herd.train +experiment=diffusion       # trainer.dataset=data/demos; diffusion=paper on a GPU
# Its checkpoints are a path policy (policy.type=diffusion_path: state + goal -> waypoints), not an env
# policy, so there is no final env evaluation. To play the "only diffusion" ablation, compose it with a
# trained Q-network: policy.type=q_diffusion policy.checkpoints.qnet=<SAM/HeRD run> eval.episodes=20
# (in Python: load_policy(<this run>, components={"qnet": <SAM run>}, policy_type="q_diffusion")).
defaults:
  - /diffusion: lite  # the network and sampler (lite | paper); not in the root defaults, so DQN configs stay as they were
  - override /trainer: diffusion
  - override /env: large_empty

name: diffusion
env:
  low_level: diffusion  # what q_diffusion evaluations of these checkpoints run with
policy:
  type: diffusion_path
trainer:  # the CPU recipe for lite (docs/low_level.md, "Measured"); conf/trainer/diffusion.yaml keeps the reference's values
  lr: 1.0e-3  # reference 1e-4 is for ~265k steps: at 1e-4, 5,000 steps of lite still draw paths 1.6x too long
  total_steps: 4000  # about 9 minutes alone on the 2-core CPU
run:
  threads: 1  # CPU: 5x faster than torch's 2 threads on the shared 2-core CPU (docs/low_level.md); more on a many-core CPU
  checkpoint_every: 500  # optimizer steps
  log_every: 50
  eval_every: 250  # validation loss every 250 steps; the best goes to checkpoints/best
eval:
  layouts: [large_empty]
  episodes: 0  # diffusion_path needs a goal from elsewhere: no env evaluation

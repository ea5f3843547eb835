# @package _global_
# HeRD (paper §III): _herd_base.yaml's high level with the diffusion low level in the loop (each step: the
# shortest path where it pushes a box, else a diffusion path). Needs a trained diffusion low level
# (docs/experiments.md, "HeRD end to end"):
#   python -m herd.collect out=data/demos && python -m herd.train +experiment=diffusion
#   python -m herd.train +experiment=herd            # qnet=paper diffusion=paper device=cuda on a GPU
# or give one: policy.checkpoints.diffusion=FOLDER.
defaults:
  - _herd_base
  - _self_

name: herd
env:
  low_level: herd
  controller:
    stop_rule: main  # the paper-era code left its stricter wall stop off whenever the diffusion low level ran
policy:
  type: herd
  checkpoints:
    diffusion: ${herd_diffusion_checkpoint:${diffusion.name}}  # what `+experiment=diffusion diffusion=<this network>` writes

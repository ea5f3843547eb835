# The reference ConditionalUnet1D (reference §10: stages 256/512/1024, kernel 5, GroupNorm 8, timestep
# embedding 256): for GPUs. Network in herd/models/unet1d.py, sampler in herd/policies/diffusion_sampler.py.
name: paper
kwargs:
  input_dim: 2  # a waypoint (x, y)
  global_cond_dim: 26  # 24 state numbers + the 2-number goal
  down_dims: [256, 512, 1024]  # widths of the levels; T = 32 -> 16 -> 8
  kernel_size: 5
  n_groups: 8  # GroupNorm groups
  step_embed_dim: 256  # sinusoidal timestep embedding -> Linear 256->1024 -> Mish -> Linear 1024->256
horizon: 32  # waypoints per path
sampler: ddim  # ddim | ddpm. ddim (eta 0): the paper's text and the design; every shipped HeRD row trained with it.
# ddpm: the reference code's sampler (DDPM-15 in every commit of it), named to reproduce that code (docs/low_level.md)
inference_steps: 15  # denoising steps at sampling
train_steps: 100  # DDPM training timesteps (squared-cosine betas, epsilon prediction, clipped x0)
timestep_spacing: leading  # diffusers' spacing: leading visits [84, 78, ..., 0] at 15 steps (reference); trailing starts at 99
eta: 0.0  # DDIM noise (0: deterministic given the initial noise)

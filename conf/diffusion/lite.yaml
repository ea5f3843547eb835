# CPU-sized ConditionalUnet1D (candidates and timings that chose it: experiments/diffusion_lite_design.md).
name: lite
kwargs:
  input_dim: 2  # a waypoint (x, y)
  global_cond_dim: 26  # 24 state numbers + the 2-number goal
  down_dims: [32, 64]  # widths of the two levels; T = 32 -> 16
  kernel_size: 5
  n_groups: 8  # GroupNorm groups
  step_embed_dim: 32  # sinusoidal timestep embedding -> Linear 32->128 -> Mish -> Linear 128->32
horizon: 32  # waypoints per path
sampler: ddpm  # ddpm | ddim. ddpm at 15 steps is the reference's sampler in every commit of its code, the
# paper's runs included; the paper's text says DDIM (docs/low_level.md, "Sampler"). ddim: the text's reading
inference_steps: 15  # denoising steps at sampling
train_steps: 100  # DDPM training timesteps (squared-cosine betas, epsilon prediction, clipped x0)
timestep_spacing: leading  # diffusers' spacing: leading visits [84, 78, ..., 0] at 15 steps (reference); trailing starts at 99
eta: 0.0  # DDIM noise (0: deterministic given the initial noise)

# Diffusion low level (reference §10, diffusion_policy's train_diffusion_unet_lowdim_workspace); the
# network and sampler are the `diffusion` group. Validation runs every run.eval_every steps and keeps the
# best in checkpoints/best; checkpoints every run.checkpoint_every steps (optimizer steps, not env steps).
name: diffusion  # herd.training.registry: the trainer python -m herd.train runs
dataset: data/demos  # a folder written by python -m herd.collect
val_fraction: 0.02  # demonstrations held out for the validation loss (reference val_ratio; at least one)
max_train_episodes: null  # cap on training demonstrations (reference 90; null: all)
split_seed: 42  # the split's and the cap's seed (reference)
total_steps: 4000  # optimizer steps (the reference: 5000 epochs, about 265k steps at 13,500 samples)
batch_size: 256
lr: 1.0e-4  # AdamW
beta1: 0.95
beta2: 0.999
adam_eps: 1.0e-8
weight_decay: 1.0e-6
lr_schedule: cosine  # diffusers.optimization.get_scheduler, stepped per batch
warmup_steps: 500
ema_power: 0.75  # EMA decay 1 - (1 + step) ** -0.75, at most ema_max_decay (inv_gamma 1, min 0)
ema_max_decay: 0.9999
val_batch_size: 256
val_noise_draws: 4  # fixed noise and timesteps per validation sample, the same at every validation
best_on: ema  # ema | model: the validation loss that picks checkpoints/best (the reference ranks the model's)

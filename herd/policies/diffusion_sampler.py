"""Noise schedules and the inpainted sampling loop of the diffusion path policy (reference §10).

Training adds noise with the reference's diffusers DDPMScheduler (100 steps, squared-cosine betas,
epsilon prediction, x0 clipped to [-1, 1]). Sampling by default is the paper's text ("15-step DDIM"),
diffusers' DDIMScheduler at eta 0, deterministic given the noise; `sampler="ddpm"` is the reference code's
own sampler, the same DDPMScheduler with 15 skipped ("leading") steps [84, 78, ..., 6, 0] (what every
commit of that code ran). Inpainting pins waypoint 0 to the start and waypoint T-1 to the goal before every
model call and once after the last step. All noise comes from the caller's generator(s), so a policy that seeds one
generator per episode is reproducible without every call drawing the same noise (the reference's quirk).
Everything here is in normalised space; `sample_waypoints` wraps the loop with a
herd.data.normalizer.DemoNormalizer for raw world-frame inputs and outputs.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from diffusers import DDIMScheduler, DDPMScheduler
from torch import nn

SAMPLERS = ("ddim", "ddpm")
SPACINGS = ("leading", "trailing", "linspace")  # diffusers' timestep_spacing options

Generators = torch.Generator | Sequence[torch.Generator] | None


def make_training_scheduler(train_steps: int = 100) -> DDPMScheduler:
    """The reference's training noise schedule (its `add_noise` builds the noisy targets)."""
    if train_steps < 1:
        raise ValueError(f"train_steps must be >= 1, got {train_steps}")
    return DDPMScheduler(
        num_train_timesteps=int(train_steps),
        beta_start=1e-4,
        beta_end=0.02,
        beta_schedule="squaredcos_cap_v2",
        variance_type="fixed_small",
        clip_sample=True,
        prediction_type="epsilon",
    )


def randn(shape: Sequence[int], generator: Generators, device: torch.device, dtype: torch.dtype) -> torch.Tensor:
    """N(0, I) of `shape`; with a list of generators, row i comes from generator i alone.

    One generator per batch element keeps an env's noise independent of which other envs share the batch.
    CPU generators draw on the CPU and the result moves to `device`.
    """
    shape = tuple(int(s) for s in shape)
    if generator is None or isinstance(generator, torch.Generator):
        gen_dev = generator.device if generator is not None else device
        return torch.randn(shape, generator=generator, device=gen_dev, dtype=dtype).to(device)
    gens = list(generator)
    if len(gens) != shape[0]:
        raise ValueError(f"got {len(gens)} generators for a batch of {shape[0]}")
    rows = [torch.randn(shape[1:], generator=g, device=g.device, dtype=dtype).to(device) for g in gens]
    return torch.stack(rows)


class DiffusionSampler:
    """Draws paths [B, T, 2] from a noise-prediction model (ConditionalUnet1D), endpoints inpainted.

    `sampler`: "ddim" (deterministic, eta 0) or "ddpm" (ancestral, fixed_small variance); both clip the
    predicted x0 to [-1, 1] as the training scheduler does. `timestep_spacing` is diffusers' (default
    "leading": 15 of 100 steps visit [84, 78, ..., 0], the reference's DDPM timesteps; "trailing" starts at
    t = 99). Not an nn.Module: the model is held by reference, so EMA weights copied into it are used.
    """

    def __init__(
        self,
        model: nn.Module,
        sampler: str = "ddim",
        inference_steps: int = 15,
        train_steps: int = 100,
        timestep_spacing: str = "leading",
        eta: float = 0.0,
        horizon: int = 32,
    ) -> None:
        if sampler not in SAMPLERS:
            raise ValueError(f"unknown sampler {sampler!r}; valid: {list(SAMPLERS)}")
        if timestep_spacing not in SPACINGS:
            raise ValueError(f"unknown timestep_spacing {timestep_spacing!r}; valid: {list(SPACINGS)}")
        if not 1 <= inference_steps <= train_steps:
            raise ValueError(f"inference_steps must be in [1, train_steps={train_steps}], got {inference_steps}")
        if eta < 0:
            raise ValueError(f"eta (the DDIM noise scale) must be >= 0, got {eta}")
        if horizon < 2:
            raise ValueError(f"a path needs at least 2 waypoints (start and goal), got horizon={horizon}")
        self.model = model
        self.sampler, self.inference_steps, self.train_steps = sampler, int(inference_steps), int(train_steps)
        self.eta, self.horizon, self.timestep_spacing = float(eta), int(horizon), str(timestep_spacing)
        self.training_scheduler = make_training_scheduler(train_steps)
        cls = DDIMScheduler if sampler == "ddim" else DDPMScheduler
        self.scheduler = cls.from_config(self.training_scheduler.config, timestep_spacing=timestep_spacing)
        self.scheduler.set_timesteps(self.inference_steps)
        self.timesteps: list[int] = [int(t) for t in self.scheduler.timesteps]  # high to low
        self._ddim = self._ddim_coefficients() if sampler == "ddim" and self.eta == 0 else None
        self._loop = self._denoising_loop  # compile() swaps in a compiled copy

    def _ddim_coefficients(self) -> list[tuple[torch.Tensor, ...]]:
        """Per step, diffusers' DDIM (eta 0) numbers as float32 scalars, computed as its step() does:
        (sqrt(a_t), sqrt(1 - a_t), sqrt(a_prev), sqrt(1 - a_prev)) of the cumulative alphas.

        The loop then does DDIM's update with 4 tensor ops instead of a diffusers call of about 15 (at batch
        1 that call cost as much as the U-Net); tests hold it to diffusers' step.
        """
        sch, out = self.scheduler, []
        stride = sch.config.num_train_timesteps // sch.num_inference_steps
        for t in self.timesteps:
            a_t = sch.alphas_cumprod[t]
            a_prev = sch.alphas_cumprod[t - stride] if t - stride >= 0 else sch.final_alpha_cumprod
            out.append((a_t**0.5, (1 - a_t) ** 0.5, a_prev**0.5, (1 - a_prev - 0.0) ** 0.5))
        return out

    def compile(self) -> DiffusionSampler:
        """torch.compile the denoising loop (ConditionalUnet1D with eta-0 DDIM only; else a no-op).

        About 40 s to compile on first use (inductor caches it for later processes); then a batch-1 path
        samples 2 to 3 times faster on CPU (experiments/train_speed). The numbers match the eager loop to
        float tolerance, not bit for bit.
        """
        if self._ddim is not None and hasattr(self.model, "denoise"):
            self._loop = torch.compile(self._denoising_loop, dynamic=False)
        return self

    def _denoising_loop(
        self, x: torch.Tensor, film: torch.Tensor, start: torch.Tensor, goal: torch.Tensor
    ) -> torch.Tensor:
        """Every eta-0 DDIM step of the ConditionalUnet1D, endpoints inpainted before each model call."""
        for i, (a_t, b_t, a_prev, b_prev) in enumerate(self._ddim):
            x = torch.cat((start[:, None], x[:, 1:-1], goal[:, None]), dim=1)  # inpaint, out of place
            eps = self.model.denoise(x, film[i])  # [B, T, 2]
            x0 = ((x - b_t * eps) / a_t).clamp(-1.0, 1.0)
            x = a_prev * x0 + b_prev * eps
        return x

    @staticmethod
    def inpaint(x: torch.Tensor, start: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        """Pin waypoint 0 to start [B, 2] and the last waypoint to goal [B, 2] (in place on x [B, T, 2])."""
        x[:, 0] = start
        x[:, -1] = goal
        return x

    @torch.no_grad()
    def sample(
        self,
        cond: torch.Tensor,
        start: torch.Tensor,
        goal: torch.Tensor,
        generator: Generators = None,
    ) -> torch.Tensor:
        """cond [B, 26] (normalised state + goal), start [B, 2], goal [B, 2] (normalised waypoint space).

        Returns normalised waypoints [B, T, 2] whose first and last rows equal start and goal exactly.
        `generator`: one torch.Generator for the batch, one per batch element, or None (global RNG).
        """
        if cond.ndim != 2 or start.shape != (cond.shape[0], 2) or goal.shape != (cond.shape[0], 2):
            shapes = f"cond {tuple(cond.shape)}, start {tuple(start.shape)}, goal {tuple(goal.shape)}"
            raise ValueError(f"need cond [B, D], start [B, 2], goal [B, 2]; got {shapes}")
        b, dev, dtype = cond.shape[0], cond.device, cond.dtype
        start, goal = start.to(dev, dtype), goal.to(dev, dtype)
        x = randn((b, self.horizon, 2), generator, dev, dtype)  # [B, T, 2]
        steps = torch.tensor(self.timesteps, device=dev)  # [S]
        if hasattr(self.model, "condition") and hasattr(self.model, "denoise"):
            # ConditionalUnet1D: the FiLM inputs of all S steps in one call (they do not depend on x)
            film = self.model.condition(steps.repeat_interleave(b), cond.repeat(len(steps), 1))  # [S*B, F, 1]
            film = film.view(len(steps), b, *film.shape[1:])  # [S, B, F, 1]
            if self._ddim is not None:
                return self.inpaint(self._loop(x, film, start, goal), start, goal)

            def predict(i: int, x: torch.Tensor) -> torch.Tensor:
                return self.model.denoise(x, film[i])

        else:  # any other noise model with the (sample, timestep, cond) signature

            def predict(i: int, x: torch.Tensor) -> torch.Tensor:
                return self.model(x, steps[i].expand(b), cond)

        step_kw = {"eta": self.eta} if self.sampler == "ddim" else {}
        for i, t in enumerate(self.timesteps):
            self.inpaint(x, start, goal)
            eps = predict(i, x)  # [B, T, 2]
            if self.sampler == "ddim" and self.eta > 0:
                step_kw["variance_noise"] = randn(x.shape, generator, dev, dtype)
            elif self.sampler == "ddpm":
                step_kw["generator"] = _as_diffusers_generator(generator)
            x = self.scheduler.step(eps, t, x, return_dict=False, **step_kw)[0]
        return self.inpaint(x, start, goal)


def _as_diffusers_generator(generator: Generators) -> torch.Generator | list[torch.Generator] | None:
    # diffusers' randn_tensor draws row i from generator i when given a list (as randn above does)
    return generator if generator is None or isinstance(generator, torch.Generator) else list(generator)


def sample_waypoints(
    sampler: DiffusionSampler,
    normalizer: nn.Module,
    state: torch.Tensor,
    goal: torch.Tensor,
    start: torch.Tensor,
    generator: Generators = None,
) -> torch.Tensor:
    """Raw world-frame path [B, T, 2] from raw state [B, 24], goal [B, 2] and start [B, 2].

    `normalizer` is the DemoNormalizer saved with the model (keys `state`, `goal`, `waypoints`). The
    condition is [normalised state, normalised goal] (the dataset's order); start and goal are inpainted
    in waypoint space, and the raw endpoints are written back after unnormalising so they hold exactly.
    """
    cond = torch.cat((normalizer["state"].normalize(state), normalizer["goal"].normalize(goal)), dim=-1)
    wp = normalizer["waypoints"]
    path = wp.unnormalize(sampler.sample(cond, wp.normalize(start), wp.normalize(goal), generator))
    return DiffusionSampler.inpaint(path, start.to(path), goal.to(path))

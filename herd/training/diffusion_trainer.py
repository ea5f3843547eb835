"""Training of the diffusion low level on demonstrations (reference §10's table): `trainer.name=diffusion`.

Each step draws a batch of suffix samples (herd.data.DemoDataset, normalised with the normaliser fitted on
the training split), noises the waypoints at t ~ U{0..train_steps-1} with the reference's DDPMScheduler
and regresses the noise (MSE on epsilon) with AdamW under a per-batch warm-up + cosine schedule; an EMA
of the weights is what the policy samples with. Every `run.eval_every` steps the validation loss of the
held-out demonstrations (model and EMA, fixed noise) is logged and an improvement is written to
`checkpoints/best/`. Checkpoints every `run.checkpoint_every` steps; running the same command again
resumes from `last` with the same batches, noise, optimizer, schedule and EMA (bit-identical on one
device and thread count).

A checkpoint's state.pt holds `diffusion` (EMA weights, normaliser and network/sampler options: what
herd.policies.registry rebuilds a DiffusionPathPolicy from), the raw model, optimizer, LR schedule,
counters and RNG states. It is a path policy, not an env policy: it needs a goal from elsewhere.
"""

from __future__ import annotations

import copy
import logging
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from omegaconf import OmegaConf
from torch import nn

from herd.io.checkpoint import Checkpointer, load_checkpoint, rng_state, set_rng_state
from herd.io.progress import ProgressBar
from herd.io.threads import set_threads
from herd.training.builders import resolve_device
from herd.training.registry import check_policy_config
from herd.training.run_logger import RunLogger
from herd.training.settings import ConfigError, check_config

_log = logging.getLogger(__name__)

VAL_NOISE_SEED = 1_000_003  # the validation noise is the same at every validation (and across resumes)


class EMA:
    """Exponential moving average of a model's parameters (buffers copied), diffusion_policy's schedule:
    decay 0 for the first two updates, then 1 - (1 + k) ** -power for the k-th, at most `max_decay`.

    Twenty lines instead of diffusers' EMAModel, whose module costs about a second of imports.
    """

    def __init__(self, model: nn.Module, power: float = 0.75, max_decay: float = 0.9999) -> None:
        self.model = copy.deepcopy(model).eval().requires_grad_(False)
        self.power, self.max_decay = float(power), float(max_decay)
        self.updates = 0

    def decay(self) -> float:
        """The decay the next update uses."""
        step = max(0, self.updates - 1)
        return 0.0 if step <= 0 else min(self.max_decay, max(0.0, 1.0 - (1.0 + step) ** -self.power))

    @torch.no_grad()
    def update(self, model: nn.Module) -> None:
        decay = self.decay()
        for ema, param in zip(self.model.parameters(), model.parameters(), strict=True):
            ema.lerp_(param.detach(), 1.0 - decay)  # ema = decay * ema + (1 - decay) * param
        for ema, buf in zip(self.model.buffers(), model.buffers(), strict=True):
            ema.copy_(buf)
        self.updates += 1


def _dataset_error(path: str) -> str | None:
    folder = Path(path)
    if not (folder / "meta.json").is_file():
        what = "does not exist" if not folder.exists() else "is not a demonstration dataset (no meta.json)"
        return (
            f"trainer.dataset={path}: the folder {what}; collect one with "
            f"python -m herd.collect out={path} (docs/low_level.md, 'Demonstrations')"
        )
    return None


class DiffusionTrainer(RunLogger):
    """`DiffusionTrainer(cfg, run_dir).run()`: train the diffusion path model, checkpoint, resume."""

    PROVIDES = ("diffusion",)  # the policy component its checkpoints hold (herd.policies.registry)

    @staticmethod
    def check(cfg: Any) -> None:
        """This trainer's own start-up checks (the schema is checked before): one ConfigError."""
        from herd.models import UNET_PRESETS

        problems = []
        diffusion = cfg.get("diffusion")
        if diffusion is None:
            problems.append("diffusion: missing (network and sampler); use +experiment=diffusion or +diffusion=lite")
        elif str(diffusion.name) not in UNET_PRESETS:
            problems.append(f"diffusion.name={diffusion.name}: unknown network; presets: {', '.join(UNET_PRESETS)}")
        problem = _dataset_error(str(cfg.trainer.dataset))
        if problem:
            problems.append(problem)
        if int(cfg.trainer.warmup_steps) > int(cfg.trainer.total_steps):
            problems.append(
                f"trainer.warmup_steps={cfg.trainer.warmup_steps} exceeds trainer.total_steps={cfg.trainer.total_steps}"
            )
        if problems:
            raise ConfigError("; ".join(problems))

    def __init__(self, cfg: Any, run_dir: str | Path) -> None:
        from herd.data import DemoDataset
        from herd.models import make_unet
        from herd.policies.diffusion_sampler import make_training_scheduler

        self.cfg, self.run_dir = cfg, Path(run_dir)
        self.config = OmegaConf.to_container(cfg, resolve=True)
        check_config(cfg)
        check_policy_config(cfg, self.PROVIDES)
        self.check(cfg)
        t, d = cfg.trainer, cfg.diffusion
        self.device = resolve_device(cfg.device)
        set_threads(cfg.run.threads, "run.threads")
        torch.manual_seed(int(cfg.seed))
        np.random.seed(int(cfg.seed) % 2**32)
        split = {"val_fraction": float(t.val_fraction), "max_train_episodes": t.max_train_episodes}
        train = DemoDataset(str(t.dataset), "train", seed=int(t.split_seed), **split)
        val = DemoDataset(str(t.dataset), "val", seed=int(t.split_seed), verify=False, **split)
        self.dataset_info = {
            "stored": train.num_stored,
            "train_demonstrations": len(train.demonstrations),
            "val_demonstrations": len(val.demonstrations),
            "train_samples": len(train),
            "val_samples": len(val),
        }
        try:
            self.model = make_unet(str(d.name), **dict(d.kwargs or {})).to(self.device)
        except (TypeError, ValueError) as err:
            raise ConfigError(f"diffusion.kwargs: {' '.join(str(err).split())}") from None
        self.horizon = int(d.horizon)
        if tuple(train[0]["waypoints"].shape) != (self.horizon, 2):
            points = train[0]["waypoints"].shape[0]
            raise ConfigError(f"diffusion.horizon={self.horizon}: the dataset's paths have {points} points")
        self.ema = EMA(self.model, float(t.ema_power), float(t.ema_max_decay))
        self.noise_scheduler = make_training_scheduler(int(d.train_steps))
        self.optimizer = torch.optim.AdamW(
            self.model.parameters(),
            lr=float(t.lr),
            betas=(float(t.beta1), float(t.beta2)),
            eps=float(t.adam_eps),
            weight_decay=float(t.weight_decay),
        )
        from diffusers.optimization import get_scheduler

        self.lr_schedule = get_scheduler(
            str(t.lr_schedule),
            self.optimizer,
            num_warmup_steps=int(t.warmup_steps),
            num_training_steps=int(t.total_steps),
        )
        self.generator = torch.Generator().manual_seed(int(cfg.seed))  # batches' noise and timesteps
        self.checkpoints = Checkpointer(self.run_dir / "checkpoints")
        self.steps = 0
        self.best: dict[str, Any] | None = None
        self.resumed_from: Path | None = None
        self._epoch: tuple[int, torch.Tensor] | None = None
        self.normalizer = train.normalizer
        self._restore()  # a resumed run keeps its checkpoint's normaliser: the model's input space never moves
        self.normalizer = self.normalizer.to(self.device)
        self.train_data = self._normalised(train)
        self.val_data = self._normalised(val) if len(val) else None
        self.val_noise = self._fixed_val_noise() if self.val_data is not None else None

    @property
    def frames(self) -> int:
        """Optimizer steps done (the counter herd.train reports for every trainer)."""
        return self.steps

    @property
    def evaluates_in_env(self) -> bool:
        """False for diffusion_path, which needs a goal from elsewhere: herd.train then skips the env evaluation."""
        return str(self.cfg.policy.type) != "diffusion_path"

    # --- data ---------------------------------------------------------------------------------
    def _normalised(self, dataset: Any) -> dict[str, torch.Tensor]:
        """Every sample on the device: normalised waypoints [S, T, 2] and condition [S, 26] (state, goal)."""
        data, norm = dataset.tensors(), self.normalizer
        state, goal = (data[k].to(self.device, torch.float32) for k in ("state", "goal"))
        return {
            "waypoints": norm["waypoints"].normalize(data["waypoints"].to(self.device, torch.float32)),
            "cond": torch.cat((norm["state"].normalize(state), norm["goal"].normalize(goal)), dim=-1),
        }

    def _batch_indices(self, step: int) -> torch.Tensor:
        """The samples of optimizer step `step`: shuffled epochs, each permutation a function of (seed, epoch)."""
        n, size = len(self.train_data["cond"]), int(self.cfg.trainer.batch_size)
        per_epoch = math.ceil(n / size)
        epoch, j = divmod(step, per_epoch)
        if self._epoch is None or self._epoch[0] != epoch:
            gen = torch.Generator().manual_seed(int(self.cfg.seed) * 1_000_033 + epoch)
            self._epoch = (epoch, torch.randperm(n, generator=gen))
        return self._epoch[1][j * size : (j + 1) * size]

    def _fixed_val_noise(self) -> list[tuple[torch.Tensor, torch.Tensor]]:
        """(noise, timesteps) per draw for every validation sample, the same at every validation."""
        gen = torch.Generator().manual_seed(VAL_NOISE_SEED)
        n, steps = len(self.val_data["cond"]), self.noise_scheduler.config.num_train_timesteps
        draws = []
        for _ in range(int(self.cfg.trainer.val_noise_draws)):
            noise = torch.randn((n, self.horizon, 2), generator=gen)
            t = torch.randint(0, steps, (n,), generator=gen)
            draws.append((noise.to(self.device), t.to(self.device)))
        return draws

    # --- checkpoints --------------------------------------------------------------------------
    def state(self) -> dict[str, Any]:
        from herd.policies.diffusion_path import diffusion_state

        return {
            "diffusion": diffusion_state(self.ema.model, self.normalizer, self.config["diffusion"]),
            "model": self.model.state_dict(),
            "ema": {"updates": self.ema.updates},
            "optimizer": self.optimizer.state_dict(),
            "lr_schedule": self.lr_schedule.state_dict(),
            "counters": {"steps": self.steps},
            "generator": self.generator.get_state(),
            "rng": rng_state(),
            "dataset": dict(self.dataset_info),
        }

    def save(self) -> Path:
        return self.checkpoints.save(self.steps, self.state(), self.config)

    def _restore(self) -> None:
        from herd.policies.diffusion_path import DiffusionPathPolicy

        self.best = self.checkpoints.best_score(expected_config=self.config)
        folder = self.checkpoints.latest()
        if folder is None:
            return
        state, _ = load_checkpoint(folder, expected_config=self.config)
        saved = DiffusionPathPolicy.from_state(state["diffusion"])
        self.normalizer = saved.normalizer
        self.model.load_state_dict(state["model"])
        self.ema.model.load_state_dict(saved.model.state_dict())
        self.ema.updates = int(state["ema"]["updates"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.lr_schedule.load_state_dict(state["lr_schedule"])
        self.steps = int(state["counters"]["steps"])
        self.generator.set_state(state["generator"])
        set_rng_state(state["rng"])
        if state.get("dataset", {}).get("stored") != self.dataset_info["stored"]:
            _log.warning(
                "%s holds %s demonstrations, the checkpoint was trained on %s; training goes on with the new ones "
                "and the checkpoint's normaliser",
                self.cfg.trainer.dataset,
                self.dataset_info["stored"],
                state.get("dataset", {}).get("stored"),
            )
        self.resumed_from = folder

    # --- training -----------------------------------------------------------------------------
    def _loss(self, model: nn.Module, x0: torch.Tensor, cond: torch.Tensor, noise: torch.Tensor, t: torch.Tensor):
        noisy = self.noise_scheduler.add_noise(x0, noise, t)
        with torch.autocast(self.device.type, dtype=torch.bfloat16, enabled=bool(self.cfg.run.bf16)):
            pred = model(noisy, t, cond)
        return F.mse_loss(pred.float(), noise)

    def learn(self) -> float:
        """One optimizer step on the next batch; returns its loss."""
        idx = self._batch_indices(self.steps).to(self.device)
        x0, cond = self.train_data["waypoints"][idx], self.train_data["cond"][idx]
        noise = torch.randn(x0.shape, generator=self.generator).to(self.device)
        t = torch.randint(0, self.noise_scheduler.config.num_train_timesteps, (len(idx),), generator=self.generator)
        loss = self._loss(self.model, x0, cond, noise, t.to(self.device))
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        self.lr_schedule.step()
        self.ema.update(self.model)
        self.steps += 1
        return float(loss.detach())

    @torch.no_grad()
    def validation_loss(self) -> dict[str, float]:
        """Mean noise-prediction MSE on the validation split, for the model and its EMA (fixed noise)."""
        out = {}
        size = int(self.cfg.trainer.val_batch_size)
        x0_all, cond_all = self.val_data["waypoints"], self.val_data["cond"]
        was_training = self.model.training
        self.model.eval()
        for name, model in (("loss", self.model), ("loss_ema", self.ema.model)):
            total = 0.0
            for noise_all, t_all in self.val_noise:
                for i in range(0, len(cond_all), size):
                    s = slice(i, i + size)
                    loss = self._loss(model, x0_all[s], cond_all[s], noise_all[s], t_all[s])
                    total += float(loss) * len(cond_all[s])
            out[name] = total / (len(cond_all) * len(self.val_noise))
        self.model.train(was_training)
        return out

    def validate(self, logger: Any | None) -> dict[str, float]:
        """Log the validation losses; write `best` if the chosen one (trainer.best_on) improved."""
        losses = self.validation_loss()
        key = "loss_ema" if self.cfg.trainer.best_on == "ema" else "loss"
        if self.best is None or losses[key] < float(self.best["val_loss"]):
            self.best = {
                "step": self.steps,
                "val_loss": losses[key],
                "best_on": str(self.cfg.trainer.best_on),
                "val_loss_model": losses["loss"],
                "val_loss_ema": losses["loss_ema"],
                "val_samples": self.dataset_info["val_samples"],
            }
            self.checkpoints.save_best(self.state(), self.config, self.best)
        if logger is not None:
            for name, value in losses.items():
                logger.log_scalar(f"val/{name}", value, step=self.steps)
            logger.log_scalar("val/best_loss", float(self.best["val_loss"]), step=self.steps)
        return losses

    def run(self) -> dict[str, Any]:
        r, target = self.cfg.run, int(self.cfg.trainer.total_steps)
        if self.steps >= target:
            return self.summary(finished=True)
        logger = self.logger
        every, limit = int(r.eval_every), float(r.max_wall_minutes)
        if every and self.val_data is None:
            _log.warning("no validation demonstrations (trainer.val_fraction=0 or a single demo): no val loss, no best")
        bar = ProgressBar(total=target, initial=self.steps, disable=not r.progress_bar, unit="step", dynamic_ncols=True)
        started = last_time = time.perf_counter()
        last_steps, losses, postfix = self.steps, [], {}
        stopped_early = False
        self.model.train()
        try:
            while self.steps < target:
                losses.append(self.learn())
                bar.update(1)
                if self.steps % int(r.log_every) == 0 or self.steps == target:
                    now = time.perf_counter()
                    metrics = {
                        "train/loss": float(np.mean(losses)),
                        "train/lr": float(self.lr_schedule.get_last_lr()[0]),
                        "train/ema_decay": self.ema.decay(),
                        "time/updates_per_s": (self.steps - last_steps) / max(now - last_time, 1e-9),
                    }
                    if logger is not None:
                        for key, value in metrics.items():
                            logger.log_scalar(key, value, step=self.steps)
                    postfix.update(loss=f"{metrics['train/loss']:.4f}", ups=f"{metrics['time/updates_per_s']:.1f}")
                    bar.set_postfix(postfix)
                    losses, last_time, last_steps = [], now, self.steps
                if every and self.val_data is not None and (self.steps % every == 0 or self.steps == target):
                    postfix["val"] = f"{self.validate(logger)['loss_ema']:.4f}"
                    bar.set_postfix(postfix)
                if self.steps % int(r.checkpoint_every) == 0 and self.steps < target:
                    self.save()
                if limit > 0 and time.perf_counter() - started > 60 * limit and self.steps < target:
                    stopped_early = True
                    break
        finally:
            bar.close()
        self.save()
        return self.summary(finished=not stopped_early)

    def summary(self, finished: bool) -> dict[str, Any]:
        return {
            "frames": self.steps,
            "steps": self.steps,
            "finished": finished,
            "best_val_loss": None if self.best is None else float(self.best["val_loss"]),
            "best_step": None if self.best is None else int(self.best["step"]),
            "resumed_from": str(self.resumed_from) if self.resumed_from else None,
            "run_dir": str(self.run_dir),
            **{f"dataset_{k}": v for k, v in self.dataset_info.items()},
        }

"""Typed schemas of the run config: what each key is, its type and its range; the values live in conf/.

`check_config(cfg)` runs before anything is built and raises one ConfigError naming every unknown,
missing, mistyped or out-of-range key (with the closest known name for a typo). The world and reward
sections are checked by herd.world.config when the env is built.

Run infrastructure (`run.*`: threads, envs, checkpoint and log cadence, periodic evaluation, progress
bar, device options, wall-time limit) is one schema every trainer shares; each trainer has its own
schema of algorithm hyperparameters under `trainer.*`, chosen by `trainer.name`.
"""

from __future__ import annotations

import difflib
import re
from dataclasses import MISSING, dataclass, fields
from typing import Any, get_type_hints

from omegaconf import DictConfig, OmegaConf

from herd.training.collector_choice import COLLECTORS

_FOLDER_NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]{0,99}")  # run.name: one folder, safe for Hydra


class ConfigError(ValueError):
    """A config that cannot run: `python -m herd.train` prints it as one line, before any folder is made."""


def positive(*names: str):
    """A __post_init__ check: these fields must be >= 1 (or > 0 for floats)."""

    def check(self) -> list[str]:
        return [f"{n} must be positive, got {getattr(self, n)}" for n in names if not getattr(self, n) > 0]

    return check


def non_negative(*names: str):
    def check(self) -> list[str]:
        return [f"{n} must be >= 0, got {getattr(self, n)}" for n in names if getattr(self, n) < 0]

    return check


def _threads_problems(threads: int | str) -> list[str]:
    from herd.io.threads import thread_count

    try:
        thread_count(threads)
    except ValueError as err:
        return [str(err)]
    return []


@dataclass
class RunSettings:
    """Run infrastructure shared by every trainer (`run.*`)."""

    threads: int | str  # torch CPU threads: auto (one per process), N, or 0 (torch's default); herd.io.threads
    num_envs: int  # > 1: a ParallelEnv of that many workers
    checkpoint_every: int  # env steps (or trainer steps) between checkpoints
    log_every: int  # steps between logged scalars
    eval_every: int  # steps between periodic greedy evaluations (0: off); the best goes to checkpoints/best
    eval_episodes: int  # episodes per layout in each periodic evaluation
    eval_seed: int  # stream seed of the periodic evaluation, held out from the test seed eval.seed
    progress_bar: bool
    channels_last: bool  # NHWC Q-network weights and input (SpatialQNet.use_channels_last)
    bf16: bool  # autocast the forward passes and the loss in bfloat16
    max_wall_minutes: float  # > 0: checkpoint and stop after this many minutes (resume by running again)
    # sync: collect, then learn, in one process; overlap: the learner in a second process, one round behind;
    # auto: overlap on two or more cores (herd.training.collector_choice)
    collector: str = "auto"
    learner_threads: int = 0  # overlap: torch threads of the learner process (0: run.threads)
    # keep freed blocks in the process (glibc malloc): no page faults per update; herd.io.allocator
    retain_freed_memory: bool = True
    # torch.compile the Q-network's update and HeRD's diffusion sampler (one env); minutes to compile once
    compile: bool = False
    name: str | None = None  # the run folder's name (null: from the overrides, herd.io.run_names)

    CHECKS = (
        positive("num_envs", "checkpoint_every", "log_every"),
        non_negative("eval_every", "learner_threads"),
        lambda s: _threads_problems(s.threads),
        lambda s: [] if s.collector in COLLECTORS else [f"collector must be one of {COLLECTORS}, got {s.collector!r}"],
        lambda s: (
            []
            if s.name is None or (_FOLDER_NAME.fullmatch(s.name) and s.name != "latest")
            else [
                f"name must be letters, digits, '.', '_' and '-' (not starting with '.', not 'latest'), at most 100, "
                f"got {s.name!r}"
            ]
        ),
    )


@dataclass
class DQNSettings:
    """Double DQN hyperparameters (`trainer.*` with trainer.name=dqn); reference values in conf/trainer/dqn.yaml."""

    name: str
    total_steps: int  # env steps after the warm-up
    learning_starts: int  # uniform random actions before learning starts
    batch_size: int
    buffer_size: int
    updates_per_step: int
    frames_per_batch: int  # env steps per env collected between update rounds
    gamma: float
    eps_init: float
    eps_end: float
    eps_steps: int
    target_update_every: int
    lr: float
    momentum: float
    weight_decay: float
    grad_clip: float
    init_qnet: str = ""  # a checkpoint whose Q-network a fresh run starts from (fine-tuning); "": random init
    warmup: str = "uniform"  # uniform: random pixels until learning_starts (reference); policy: at eps_init

    CHECKS = (
        positive("total_steps", "batch_size", "buffer_size", "frames_per_batch", "target_update_every", "lr"),
        non_negative("learning_starts", "updates_per_step", "eps_steps", "weight_decay"),
        lambda s: [] if s.warmup in ("uniform", "policy") else [f"warmup must be uniform or policy, got {s.warmup!r}"],
    )


# diffusers.optimization.get_scheduler names that need no more than warm-up and total steps
LR_SCHEDULES = ("cosine", "linear", "constant", "constant_with_warmup", "cosine_with_restarts", "polynomial")


@dataclass
class DiffusionSettings:
    """Diffusion low-level training (`trainer.*` with trainer.name=diffusion); reference §10 values in
    conf/trainer/diffusion.yaml. Validation runs every `run.eval_every` steps, checkpoints every
    `run.checkpoint_every` steps (optimizer steps, not env steps)."""

    name: str
    dataset: str  # folder written by python -m herd.collect (relative to the working directory)
    val_fraction: float  # share of demonstrations held out for the validation loss (reference 0.02)
    max_train_episodes: int | None  # cap on training demonstrations (reference 90; null: all)
    split_seed: int  # seed of the split and of the cap (reference 42)
    total_steps: int  # optimizer steps (batches) in all
    batch_size: int
    lr: float
    beta1: float
    beta2: float
    adam_eps: float
    weight_decay: float
    lr_schedule: str  # a diffusers.optimization.get_scheduler name, stepped per batch
    warmup_steps: int
    ema_power: float  # EMA decay 1 - (1 + step) ** -power, capped at ema_max_decay (diffusion_policy's)
    ema_max_decay: float
    val_batch_size: int
    val_noise_draws: int  # fixed noise draws per validation sample (the 2 % split is small: less variance)
    best_on: str  # ema | model: whose validation loss picks checkpoints/best (the policy samples with EMA)

    CHECKS = (
        positive("total_steps", "batch_size", "lr", "val_batch_size", "val_noise_draws"),
        non_negative("warmup_steps", "weight_decay", "ema_power"),
        lambda s: [f"val_fraction must be in [0, 1), got {s.val_fraction}"] if not 0 <= s.val_fraction < 1 else [],
        lambda s: [f"beta{i} must be in [0, 1), got {b}" for i, b in ((1, s.beta1), (2, s.beta2)) if not 0 <= b < 1],
        lambda s: [f"ema_max_decay must be in [0, 1], got {s.ema_max_decay}"] if not 0 <= s.ema_max_decay <= 1 else [],
        lambda s: [f"best_on must be ema or model, got {s.best_on!r}"] if s.best_on not in ("ema", "model") else [],
        lambda s: (
            [f"max_train_episodes must be >= 1 or null, got {s.max_train_episodes}"]
            if s.max_train_episodes is not None and s.max_train_episodes < 1
            else []
        ),
        lambda s: [f"dataset must name a folder, got {s.dataset!r}"] if not s.dataset.strip() else [],
        lambda s: (
            [f"lr_schedule must be one of {', '.join(LR_SCHEDULES)}, got {s.lr_schedule!r}"]
            if s.lr_schedule not in LR_SCHEDULES
            else []
        ),
    )


@dataclass
class DiffusionModelSettings:
    """The diffusion network and sampler (`diffusion.*`, conf/diffusion/{lite,paper}.yaml)."""

    name: str  # a herd.models.UNET_PRESETS name; kwargs override its keywords
    kwargs: dict  # ConditionalUnet1D constructor arguments
    horizon: int  # waypoints per path
    sampler: str  # ddim | ddpm
    inference_steps: int
    train_steps: int  # DDPM training timesteps
    timestep_spacing: str  # diffusers' leading | trailing | linspace
    eta: float  # DDIM noise (0: deterministic given the initial noise)

    CHECKS = (
        positive("horizon", "inference_steps", "train_steps"),
        non_negative("eta"),
        lambda s: [f"sampler must be ddim or ddpm, got {s.sampler!r}"] if s.sampler not in ("ddim", "ddpm") else [],
        lambda s: (
            [f"timestep_spacing must be leading, trailing or linspace, got {s.timestep_spacing!r}"]
            if s.timestep_spacing not in ("leading", "trailing", "linspace")
            else []
        ),
        lambda s: (
            [f"inference_steps must be <= train_steps ({s.train_steps}), got {s.inference_steps}"]
            if s.inference_steps > s.train_steps
            else []
        ),
    )


@dataclass
class QNetSettings:
    name: str  # paper | lite
    kwargs: dict  # constructor arguments of that network


@dataclass
class PolicySettings:
    type: str  # a registered policy type (herd.policies.registry)
    checkpoints: dict  # component -> checkpoint folder trained elsewhere


@dataclass
class EvalSettings:
    """The final evaluation on the test seeds (`eval.*`)."""

    layouts: list
    episodes: int
    seed: int
    videos: int
    log_videos: bool
    baselines: list
    overwrite: bool
    workers: int | str = "auto"  # processes playing the episodes (herd.evaluation.parallel; checked there)

    CHECKS = (non_negative("episodes", "videos"),)


@dataclass
class LoggerSettings:
    backend: str  # csv | wandb | tensorboard | none
    project: str = "herd"  # wandb only
    mode: str = "offline"  # wandb only


TRAINER_SCHEMAS: dict[str, type] = {"dqn": DQNSettings, "diffusion": DiffusionSettings}
SECTIONS: dict[str, type] = {
    "run": RunSettings,
    "qnet": QNetSettings,
    "policy": PolicySettings,
    "eval": EvalSettings,
    "logger": LoggerSettings,
}
# Checked when present: only some runs have them (the diffusion experiment adds `diffusion`; the DQN runs
# leave it out, so their recorded configs, and the resume check against them, stay as they were).
OPTIONAL_SECTIONS: dict[str, type] = {"diffusion": DiffusionModelSettings}
TOP_LEVEL = {"name": str, "seed": int, "device": str}


def check_config(cfg: Any) -> None:
    """One ConfigError listing every problem of the training config, or nothing."""
    data = OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else dict(cfg)
    problems: list[str] = []
    for key, kind in TOP_LEVEL.items():
        if key not in data:
            problems.append(f"{key}: missing")
        elif not _fits(data[key], kind):
            problems.append(f"{key}: expected {kind.__name__}, got {data[key]!r}")
    for section, schema in SECTIONS.items():
        problems += check_section(schema, data.get(section), section)
    for section, schema in OPTIONAL_SECTIONS.items():
        if data.get(section) is not None:
            problems += check_section(schema, data[section], section)
    trainer = data.get("trainer")
    name = trainer.get("name") if isinstance(trainer, dict) else None
    if name not in TRAINER_SCHEMAS:
        problems.append(f"trainer.name: unknown trainer {name!r}; registered: {', '.join(sorted(TRAINER_SCHEMAS))}")
    else:
        problems += check_section(TRAINER_SCHEMAS[name], trainer, "trainer")
    if problems:
        raise ConfigError("invalid config: " + "; ".join(problems))


def check_section(schema: type, values: Any, where: str) -> list[str]:
    """Problems of one section against its schema: unknown, missing, mistyped and out-of-range keys."""
    if not isinstance(values, dict):
        return [f"{where}: expected a mapping, got {values!r}"]
    hints = get_type_hints(schema)
    known = {f.name: f for f in fields(schema)}
    problems = []
    for key in sorted(set(values) - set(known)):
        close = difflib.get_close_matches(key, known, n=1)
        hint = f" (did you mean {where}.{close[0]}?)" if close else ""
        problems.append(f"{where}.{key}: unknown key{hint}")
    for key, f in known.items():
        if key not in values:
            if f.default is MISSING:
                problems.append(f"{where}.{key}: missing")
            continue
        kind = hints[key]
        if not _fits(values[key], kind):
            problems.append(f"{where}.{key}: expected {getattr(kind, '__name__', kind)}, got {values[key]!r}")
    if problems:
        return problems
    settings = schema(**values)
    for check in getattr(schema, "CHECKS", ()):
        problems += [f"{where}.{p}" for p in check(settings)]
    return problems


def _fits(value: Any, kind: Any) -> bool:
    """int takes ints (not bools), float takes ints and floats, the rest their own type."""
    if kind is bool:
        return isinstance(value, bool)
    if kind is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if kind is float:
        return isinstance(value, int | float) and not isinstance(value, bool)
    return isinstance(value, kind)

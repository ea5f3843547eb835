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
from dataclasses import MISSING, dataclass, fields
from typing import Any, get_type_hints

from omegaconf import DictConfig, OmegaConf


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


@dataclass
class RunSettings:
    """Run infrastructure shared by every trainer (`run.*`)."""

    threads: int  # torch CPU threads (0: torch's default)
    num_envs: int  # > 1: a ParallelEnv of that many workers
    checkpoint_every: int  # env steps (or trainer steps) between checkpoints
    log_every: int  # steps between logged scalars
    eval_every: int  # steps between periodic greedy evaluations (0: off); the best goes to checkpoints/best
    eval_episodes: int  # episodes per layout in each periodic evaluation
    eval_seed: int  # stream seed of the periodic evaluation, held out from the test seed eval.seed
    progress_bar: bool
    channels_last: bool  # CUDA only
    bf16: bool  # autocast the forward passes and the loss in bfloat16
    max_wall_minutes: float  # > 0: checkpoint and stop after this many minutes (resume by running again)

    CHECKS = (positive("num_envs", "checkpoint_every", "log_every"), non_negative("threads", "eval_every"))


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

    CHECKS = (
        positive("total_steps", "batch_size", "buffer_size", "frames_per_batch", "target_update_every", "lr"),
        non_negative("learning_starts", "updates_per_step", "eps_steps", "weight_decay"),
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

    CHECKS = (non_negative("episodes", "videos"),)


@dataclass
class LoggerSettings:
    backend: str  # csv | wandb | tensorboard | none
    project: str = "herd"  # wandb only
    mode: str = "offline"  # wandb only


TRAINER_SCHEMAS: dict[str, type] = {"dqn": DQNSettings}
SECTIONS: dict[str, type] = {
    "run": RunSettings,
    "qnet": QNetSettings,
    "policy": PolicySettings,
    "eval": EvalSettings,
    "logger": LoggerSettings,
}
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

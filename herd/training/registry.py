"""The trainers `python -m herd.train` can run, by `trainer.name`; each is imported only when chosen.

A trainer is a class `Trainer(cfg, run_dir)` used as a context manager (its one logger is closed on
exit) with `run() -> dict` (train or resume; the dict has at least `frames` and `finished`), `frames`,
`resumed_from` and `logger`, and `PROVIDES`: the policy components its checkpoints hold. A trainer whose
checkpoints do not act in the env on their own (a path policy that needs a goal) sets `evaluates_in_env`
False, and herd.train skips the final env evaluation.
"""

from __future__ import annotations

import importlib
from typing import Any

from herd.training.settings import ConfigError

TRAINERS: dict[str, str] = {
    "dqn": "herd.training.dqn_trainer:DQNTrainer",
    "diffusion": "herd.training.diffusion_trainer:DiffusionTrainer",
}


def trainer_class(name: str) -> type:
    """The trainer class registered as `name`, or one ValueError listing the registered ones."""
    if name not in TRAINERS:
        raise ConfigError(f"unknown trainer.name {name!r}; registered: {', '.join(sorted(TRAINERS))}")
    module, _, attr = TRAINERS[name].partition(":")
    return getattr(importlib.import_module(module), attr)


def check_policy_config(cfg: Any, provides: tuple[str, ...]) -> None:
    """`policy.type` must be registered and buildable from what the trainer provides plus `policy.checkpoints`
    (a null or empty entry is absent), each given folder holding a checkpoint."""
    from herd.io.checkpoint import CheckpointError, resolve_checkpoint
    from herd.policies.registry import COMPONENTS, check_policy_type, given_components

    policy = cfg.get("policy") or {}
    try:
        spec = check_policy_type(str(policy.get("type")))
    except ValueError as err:
        raise ConfigError(f"policy.type: {err}") from None
    given = given_components(policy.get("checkpoints"))
    unknown = sorted(set(given) - set(COMPONENTS))
    if unknown:
        raise ConfigError(f"policy.checkpoints: unknown component(s) {unknown}; registered: {sorted(COMPONENTS)}")
    missing = [c for c in spec.components if c not in provides and c not in given]
    if missing:
        raise ConfigError(
            f"policy.type={spec.name} needs component(s) {missing}: this trainer provides {list(provides)}; "
            f"give the others as policy.checkpoints.<name>=FOLDER"
        )
    for name, folder in given.items():  # a folder that holds no checkpoint fails now, not after training
        try:
            resolve_checkpoint(folder)
        except CheckpointError as err:
            hint = (
                " (train the low level first: python -m herd.train +experiment=diffusion)"
                if name == "diffusion"
                else ""
            )
            raise ConfigError(f"policy.checkpoints.{name}={folder}: {err}{hint}") from None

"""herd: HeRD (hierarchical RL + diffusion) for box delivery, built on TorchRL.

What a user composes, in one import place (`from herd import load_policy, make_env_for, bind_env`), so
nobody has to know which submodule holds what. The names resolve lazily (PEP 562 `__getattr__` over the
`_EXPORTS` table of module paths): `import herd` stays cheap (no torch) and the package's own init
imports no layer, so tests/tooling/test_import_graph.py's layer order is untouched.

`train` is the entry module herd.train itself, which is callable: `from herd import train;
run = train("+experiment=sam", "env=small_empty", total_steps=2000)` trains as `python -m herd.train`
does and returns the run folder and its summary (a function of that name here would be shadowed by the
module once anything imports it). `evaluate` is not exported; its Python form is `run_episodes`.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

# name -> the module that defines it; looked up at first access, not imported here
_EXPORTS: dict[str, str] = {
    # envs
    "BoxDeliveryEnv": "herd.envs",
    "make_env": "herd.envs",
    "make_parallel_env": "herd.envs",
    # policies
    "LoadedPolicy": "herd.policies.registry",
    "POLICY_TYPES": "herd.policies.registry",
    "load_policy": "herd.policies.registry",
    "load_component": "herd.policies.registry",
    "make_env_for": "herd.policies.registry",
    "make_policy": "herd.policies.registry",
    "bind_env": "herd.policies.binding",
    "make_herd_policy": "herd.policies.hierarchical",
    "make_qvalue_actor": "herd.policies.q_actor",
    "make_egreedy_policy": "herd.policies.q_actor",
    # evaluation
    "run_episodes": "herd.evaluation.episodes",
    # training
    "TRAINERS": "herd.training.registry",
    "trainer_class": "herd.training.registry",
}

_SUBMODULES = ("train",)  # callable entry modules
__all__ = [*_EXPORTS, *_SUBMODULES]


def __getattr__(name: str) -> Any:
    """Import the defining module on first access and cache the name here (PEP 562)."""
    if name in _SUBMODULES:  # bound here by the import itself
        return importlib.import_module(f"herd.{name}")
    if name not in _EXPORTS:
        raise AttributeError(f"module 'herd' has no attribute {name!r}")
    value = getattr(importlib.import_module(_EXPORTS[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS, *_SUBMODULES})

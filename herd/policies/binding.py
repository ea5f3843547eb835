"""Policies that act through their env's world: bound to the env they are about to act in.

A module that plans on the world (HeRD's router asks it whether a shortest path pushes; the greedy
heuristic plans its pushes on it) sets `binds_to_env = True` and has `bind(env)`; `bind_env` binds every
such module inside any composition. `env_low_level` names the env low level a module needs, so an
evaluation builds the env it can act in (`required_low_level`). Torch-light on purpose: herd.evaluation
imports it for every policy.
"""

from __future__ import annotations

from typing import Any

from torch import nn


def bind_env(policy: Any, env: Any) -> Any:
    """Bind every env-bound module inside `policy` (an nn.Module; anything else is returned as is) to `env`."""
    if isinstance(policy, nn.Module):
        for module in policy.modules():
            if getattr(module, "binds_to_env", False):
                module.bind(env)
    return policy


def unwrap_env(env: Any) -> Any:
    """The env under any TransformedEnv chain (where a world or a batch of them lives).

    An isinstance test, not hasattr(env, "base_env"): a ParallelEnv answers every attribute with a
    dispatcher to its workers, so the hasattr loop never ends on one.
    """
    from torchrl.envs import TransformedEnv  # here: this module stays torch-light for herd.evaluation

    while isinstance(env, TransformedEnv):
        env = env.base_env
    return env


def required_low_level(policy: Any) -> str | None:
    """The env low level the policy's modules need (None: whatever the config says); one ValueError if two differ."""
    if not isinstance(policy, nn.Module):
        return None
    needs = {m.env_low_level for m in policy.modules() if getattr(m, "env_low_level", None)}
    if len(needs) > 1:
        raise ValueError(f"the policy's modules need different env low levels: {sorted(needs)}")
    return needs.pop() if needs else None

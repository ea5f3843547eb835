"""Shared helpers for the env tests: a deterministic policy and quiet TorchRL logging."""

from __future__ import annotations

import os

os.environ.setdefault("RL_LOGGING_LEVEL", "WARNING")  # check_env_specs logs an INFO line per call

import numpy as np
import pytest
import torch
from tensordict import TensorDictBase

from herd.world.config import NUM_ACTIONS


class FixedActions:
    """Policy for rollouts: the same seeded sequence of pixels every run, whatever the batch shape."""

    def __init__(self, seed: int = 0) -> None:
        self.rng = np.random.default_rng(seed)

    def __call__(self, td: TensorDictBase) -> TensorDictBase:
        a = self.rng.integers(0, NUM_ACTIONS, size=td.batch_size)
        td.set("action", torch.as_tensor(a, dtype=torch.int64))
        return td


@pytest.fixture
def fixed_actions():
    return FixedActions

"""make_parallel_env: a ParallelEnv of BoxDeliveryEnvs that re-raises a worker's own error in the parent.

Plain TorchRL does not hang when a worker raises, but the parent only learns "worker 0 dead" (the
traceback goes to the worker's stderr). Here each worker appends its exception to a small file, and the
parent re-raises it with its type and message. Missing waypoint keys are sent as "none supplied"
instead of the previous step's values, which ParallelEnv's shared buffers would otherwise repeat.
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import tempfile
import weakref
from collections.abc import Mapping
from typing import Any

import torch
from tensordict import TensorDictBase
from torchrl.envs import ParallelEnv

from herd.envs.box_delivery import BoxDeliveryEnv
from herd.envs.factory import resolve_env_config
from herd.envs.specs import MAX_WAYPOINTS

_REBUILT = {e.__name__: e for e in (ValueError, TypeError, RuntimeError, IndexError, NotImplementedError)}


def make_parallel_env(
    num_workers: int,
    cfg: str | Mapping | None = None,
    *,
    seed: int | None = None,
    mp_start_method: str | None = None,
    **env_kwargs: Any,
) -> ParallelEnv:
    """`num_workers` BoxDeliveryEnvs as make_env(cfg, **env_kwargs) builds them, each in its own process.

    With `seed`, worker i gets the i-th seed of TorchRL's seed chain (set_seed), as in SerialEnv.
    Worker i is built with `batch_row=i`, so a routing query dispatched to all workers is answered per row.
    """
    if not isinstance(num_workers, int) or num_workers < 1:
        raise ValueError(f"num_workers must be a positive integer, got {num_workers!r}")
    world_cfg, options, cfg_seed = resolve_env_config(cfg, **env_kwargs)  # bad options fail here, once
    seed = seed if seed is not None else cfg_seed
    fd, error_file = tempfile.mkstemp(prefix="herd-env-errors-", suffix=".jsonl")
    os.close(fd)
    factory = functools.partial(_ReportingEnv, error_file, world_cfg, **options)
    kwargs = {} if mp_start_method is None else {"mp_start_method": mp_start_method}
    rows = [{"batch_row": i} for i in range(num_workers)]
    env = ReportingParallelEnv(num_workers, factory, error_file=error_file, create_env_kwargs=rows, **kwargs)
    if seed is not None:
        env.set_seed(seed)
    return env


class ReportingParallelEnv(ParallelEnv):
    """ParallelEnv whose failures carry the worker's exception (see the module docstring)."""

    def __init__(self, *args: Any, error_file: str, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._error_file = error_file
        self._worker_failed = False
        weakref.finalize(self, _remove, error_file)

    def close(self, *, raise_if_closed: bool = True) -> None:
        """Close; after a worker failure (already reported) the dead workers do not raise again."""
        try:
            super().close(raise_if_closed=raise_if_closed)
        except RuntimeError:
            if not self._worker_failed:
                raise
            self.is_closed = True

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        try:
            return super()._step(self._with_waypoint_keys(tensordict))
        except Exception as err:
            self._raise_worker_error(err)
            raise

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        try:
            return super()._reset(tensordict, **kwargs)
        except Exception as err:
            self._raise_worker_error(err)
            raise

    def step_and_maybe_reset(self, tensordict: TensorDictBase) -> tuple[TensorDictBase, TensorDictBase]:
        try:
            return super().step_and_maybe_reset(self._with_waypoint_keys(tensordict))
        except Exception as err:
            self._raise_worker_error(err)
            raise

    def _with_waypoint_keys(self, tensordict: TensorDictBase) -> TensorDictBase:
        keys = self.full_action_spec.keys()
        if "waypoints" not in keys or "waypoints" in tensordict:
            return tensordict
        tensordict = tensordict.copy()  # shallow: the caller's tensordict keeps its keys
        shape = tensordict.batch_size
        tensordict.set("waypoints", torch.zeros(*shape, MAX_WAYPOINTS, 2))
        tensordict.set("waypoints_valid", torch.zeros(*shape, MAX_WAYPOINTS, dtype=torch.bool))
        return tensordict

    def _raise_worker_error(self, err: Exception) -> None:
        self._worker_failed = True
        try:
            with open(self._error_file) as f:
                line = f.readline()
        except OSError:
            return
        if not line:
            return
        record = json.loads(line)
        message = f"{record['message']} (raised in ParallelEnv worker pid {record['pid']})"
        cls = _REBUILT.get(record["type"])
        raise (cls(message) if cls else RuntimeError(f"{record['type']}: {message}")) from err


class _ReportingEnv(BoxDeliveryEnv):
    """Worker side: write the exception where the parent can read it, then let the worker die."""

    def __init__(self, error_file: str, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._error_file = error_file

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        try:
            return super()._step(tensordict)
        except Exception as err:
            self._report(err)
            raise

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        try:
            return super()._reset(tensordict, **kwargs)
        except Exception as err:
            self._report(err)
            raise

    def _report(self, err: Exception) -> None:
        record = {"pid": os.getpid(), "type": type(err).__name__, "message": str(err)}
        with open(self._error_file, "a") as f:
            f.write(json.dumps(record) + "\n")


def _remove(path: str) -> None:
    with contextlib.suppress(OSError):
        os.remove(path)

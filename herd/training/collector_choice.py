"""`run.collector=auto`: the overlapped collector on two or more cores, else the synchronous loop.

Why: the overlapped collector (herd.training.overlap) puts the learner on a second core, 1.25-1.4x the
synchronous loop's env steps/s for HeRD, and it learned as the synchronous loop did within the training
seeds' spread (experiments/train_speed: SAM small_empty, 3 seeds x 20k steps per mode). On one core it
only adds a process. A run under AUTO_MIN_STEPS learning steps (smoke tests, quick checks) stays
synchronous too: starting the learner process (spawn and imports) takes about 3 s, more than it saves
on such a run (10 to 40 ms per step).

A resumed run keeps the collector it started with (its checkpoint's config records the choice), so
moving a run folder to a machine with another core count does not switch its loop mid-run.
"""

from __future__ import annotations

import os

COLLECTORS = ("auto", "sync", "overlap")  # run.collector
AUTO_MIN_STEPS = 1000  # learning steps (trainer.total_steps) from which auto may overlap


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity where the OS has one)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def choose_collector(
    setting: str, learning_steps: int, resumed_config: dict | None = None, cores: int | None = None
) -> str:
    """`sync` or `overlap` for run.collector=`setting`; `resumed_config`: the config of the checkpoint resumed."""
    if setting != "auto":
        return setting
    if resumed_config is not None:
        saved = str((resumed_config.get("run") or {}).get("collector", "sync"))  # older runs: sync
        if saved != "auto":
            return saved
    cores = usable_cores() if cores is None else int(cores)
    return "overlap" if cores >= 2 and int(learning_steps) >= AUTO_MIN_STEPS else "sync"

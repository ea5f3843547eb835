"""Wall-clock of each part of a training step, attached to a trainer's parts without changing them.

`StepProfile.attach_*` wraps bound methods on the instances a trainer built (the env's world step, the
buffer's extend and sample, the Double DQN update) and times nn.Modules by forward hooks (the Q actor with
its exploration, the path low level), so the training loop itself carries no timing code. The window
opens and closes at loop iterations (`at_step`), and whatever the named parts do not cover in it is
`other` (the collector's and TensorDict's plumbing, logging, the episode records). With the overlapped
collector the updates run in the learner process beside the loop: `update` is then the learner's own
clock, reported next to the loop's parts, which alone add up to the step.
"""

from __future__ import annotations

import threading
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

from torch import nn

PARTS = ("update", "act", "low_level", "world", "buffer", "learner_wait")


class StepProfile:
    """Seconds per named part between `start()` and `stop()`; parts outside the window are not counted."""

    def __init__(self) -> None:
        self.totals: dict[str, float] = defaultdict(float)  # every thread
        self.on_main: dict[str, float] = defaultdict(float)  # the training loop's thread only
        self.active = False
        self.started = self.stopped = 0.0
        self._open: dict[tuple[int, str], float] = {}  # (thread, part) -> start time of the open call
        self._main = threading.get_ident()
        self.side_clocks: dict[str, Callable[[], float]] = {}  # part -> seconds clock of another process
        self._side: dict[str, float] = {}

    def start(self) -> None:
        self.totals.clear()
        self.on_main.clear()
        self.active, self.started = True, time.perf_counter()
        self._side = {part: clock() for part, clock in self.side_clocks.items()}

    def stop(self) -> None:
        self.active, self.stopped = False, time.perf_counter()
        for part, clock in self.side_clocks.items():  # time spent in another process, beside the loop
            self.totals[part] += clock() - self._side[part]

    def add(self, part: str, seconds: float) -> None:
        if self.active:
            self.totals[part] += seconds
            if threading.get_ident() == self._main:
                self.on_main[part] += seconds

    def wrap_method(self, obj: Any, name: str, part: str) -> None:
        """Time every call of `obj.name` as `part` (the instance attribute shadows the class's method)."""
        inner = getattr(obj, name)

        def timed(*args: Any, **kwargs: Any) -> Any:
            t = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                self.add(part, time.perf_counter() - t)

        setattr(obj, name, timed)

    def time_module(self, module: nn.Module, part: str) -> None:
        """Time every forward of `module` as `part`, by a pre- and a post-forward hook."""

        def before(_module: nn.Module, _args: Any) -> None:
            self._open[(threading.get_ident(), part)] = time.perf_counter()

        def after(_module: nn.Module, _args: Any, _out: Any) -> None:
            t = self._open.pop((threading.get_ident(), part), None)
            if t is not None:
                self.add(part, time.perf_counter() - t)

        module.register_forward_pre_hook(before)
        module.register_forward_hook(after)

    def report(self, steps: int, updates: int) -> dict[str, float]:
        """Means in ms per env step. `other_ms` is the step less the parts timed on the loop's thread, so
        those add up to `step_ms`; `learner_side_ms` is what ran beside them (the overlapped learner)."""
        seconds = self.stopped - self.started
        n = max(steps, 1)
        step_ms = 1000 * seconds / n
        parts = {f"{p}_ms": 1000 * self.totals.get(p, 0.0) / n for p in PARTS}
        main_ms = 1000 * sum(self.on_main.values()) / n
        side_ms = 1000 * sum(self.totals.values()) / n - main_ms
        return {
            "env_steps_per_s": steps / seconds,
            "updates_per_s": updates / seconds,
            "step_ms": step_ms,
            **parts,
            "other_ms": step_ms - main_ms,
            "learner_side_ms": side_ms,
            "steps": steps,
            "updates": updates,
        }


def attach(profile: StepProfile, trainer: Any, env: Any) -> None:
    """Time a DQNTrainer's parts: its policies, buffer and update, and the world inside `env`."""
    profile.time_module(trainer.policy, "act")  # Q forward + epsilon-greedy
    if trainer.low_level is not None:
        profile.time_module(trainer.low_level, "low_level")  # routing + diffusion sample + feasibility
    base = env.base_env if hasattr(env, "base_env") else env
    for method in ("_step", "_reset"):  # physics, rewards and the observation
        profile.wrap_method(base, method, "world")
    profile.wrap_method(trainer.buffer, "extend", "buffer")
    learner = getattr(trainer, "learner", None)  # (the landed loop of e3a6fb3 has none)
    if learner is None:
        profile.wrap_method(trainer.buffer, "sample", "buffer")
        profile.wrap_method(trainer.dqn, "update", "update")
    else:  # the updates run in the learner process; the loop draws their indices and waits for them
        profile.side_clocks["update"] = lambda: learner.seconds
        profile.wrap_method(learner, "submit", "buffer")
        profile.wrap_method(trainer, "_drain", "learner_wait")


def step_window(profile: StepProfile, first: int, last: int) -> Callable[[int], None]:
    """A loop callback that starts the profile at frame `first` and stops it at frame `last`."""

    def at_step(frames: int) -> None:
        if frames == first:
            profile.start()
        elif frames == last:
            profile.stop()

    return at_step

"""Greedy evaluation during training on held-out seeds, and the score that picks the `best` checkpoint.

The protocol is the final evaluation's (`run_episodes` over `eval.layouts`, greedy, no videos) but on
the stream seed `run.eval_seed`, kept apart from the test seed `eval.seed`, so that `best` is not
chosen on the episodes it is finally reported on. It must not change training: the global RNG states
and the network's mode are put back afterwards, and the training env is never touched.

On a CPU the episodes play in `eval.workers` processes (herd.evaluation.parallel; auto: one per core),
each with a copy of the policy as it is at that step, so the training process's RNGs are not drawn at all
and the scores are the serial run's on one torch thread; on another device they play here.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import torch
from tensordict import TensorDictBase
from torch import nn

from herd.evaluation.episodes import METRICS, run_episodes
from herd.evaluation.parallel import AUTO, play_parallel, resolve_workers
from herd.io.checkpoint import rng_state, set_rng_state
from herd.policies.q_actor import make_qvalue_actor
from herd.training.settings import ConfigError


def check_options(cfg: Any) -> None:
    """One clear error at start-up for periodic-evaluation options that cannot work."""
    r = cfg.run
    try:  # the final evaluation's too
        resolve_workers(cfg.eval.get("workers", AUTO), 1)
    except ValueError as err:
        raise ConfigError(f"eval.{err}") from None
    if int(r.eval_every) < 0:
        raise ConfigError(f"run.eval_every must be >= 0 (0: off), got {r.eval_every}")
    if int(r.eval_every) == 0:
        return
    if int(r.eval_episodes) < 1:
        raise ConfigError(f"run.eval_episodes must be positive, got {r.eval_episodes}")
    if int(r.eval_seed) == int(cfg.eval.seed):
        raise ConfigError(
            f"run.eval_seed ({r.eval_seed}) equals eval.seed ({cfg.eval.seed}): the best checkpoint would "
            "be chosen on the test episodes; pick another run.eval_seed (or run.eval_every=0)"
        )


@dataclass(frozen=True)
class Score:
    """Mean boxes and distance of one periodic evaluation; more boxes wins, then a shorter distance."""

    step: int
    boxes: float
    distance: float
    episodes: int  # per layout
    layouts: list[str]
    eval_seed: int

    def beats(self, other: Score | None) -> bool:
        if other is None:
            return True
        return self.boxes > other.boxes or (self.boxes == other.boxes and self.distance < other.distance)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Score:
        return cls(**{key: data[key] for key in cls.__dataclass_fields__})


class PeriodicEval:
    """`PeriodicEval(cfg, net, device, policy)(step)`: mean metrics over `eval_episodes` per layout, and a Score.

    `policy` is the greedy policy built on `net` (default: the Q actor alone; HeRD: with its low level).
    """

    def __init__(self, cfg: Any, net: torch.nn.Module, device: torch.device, policy: nn.Module | None = None) -> None:
        r = cfg.run
        self.cfg = cfg
        self.net = net
        self.actor = _OnDevice(make_qvalue_actor(net) if policy is None else policy, device)
        self.episodes = int(r.eval_episodes)
        self.seed = int(r.eval_seed)
        self.layouts = [str(layout) for layout in cfg.eval.layouts]
        units = self.episodes * len(self.layouts)
        self.workers = resolve_workers(cfg.eval.get("workers", AUTO), units) if device.type == "cpu" else 1

    def __call__(self, step: int) -> tuple[dict[str, float], Score]:
        saved, training = rng_state(), self.net.training
        self.net.eval()
        for module in self.actor.modules():  # a path policy draws the same noise at every evaluation
            if hasattr(module, "row_generators"):
                module.reset()
        try:
            rows: list[dict[str, Any]] = []
            if self.workers > 1:
                policies = {"val": self.actor}
                play_parallel(policies, self.cfg, self.layouts, self.episodes, self.seed, self.workers, rows)
            else:
                for layout in self.layouts:
                    rows += run_episodes(self.actor, self.cfg, layout, self.episodes, self.seed, policy_name="val")
        finally:
            set_rng_state(saved)
            self.net.train(training)
        means = {m: float(np.mean([row[m] for row in rows])) for m in METRICS}
        score = Score(step, means["boxes"], means["distance"], self.episodes, self.layouts, self.seed)
        return means, score


class _OnDevice(nn.Module):
    """Runs the policy on the network's device and writes its outputs back into the (CPU) tensordict.

    An nn.Module, so run_episodes binds a hierarchical low level inside it to the episodes' env.
    """

    def __init__(self, policy: nn.Module, device: torch.device) -> None:
        super().__init__()
        self.policy, self.device = policy, device

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        out = self.policy(td.clone(False).to(self.device))
        for key in out.keys():  # noqa: SIM118 (a TensorDict: keys() is its top-level keys)
            if key not in td.keys():  # noqa: SIM118
                td.set(key, out.get(key).to("cpu"))
        return td

"""Where an evaluation episode's randomness comes from, so that any process can play episode k alone.

A serial evaluation plays each layout's episodes from one seeded stream (herd.evaluation.episodes) and
each policy's per-episode noise streams count the episodes it has played, across layouts. Both are
functions of the episode's place in that order, which lets a worker process play episode k of a layout
with exactly the room and the noise the serial run gives it:

- the room: a world draws from its RandomState only when it samples a room at reset, so the state at the
  start of episode k is that of RandomState(seed) after k + 1 room draws (the skipped first reset, then
  the episodes before it); `seek_stream` puts the env there;
- the noise: the diffusion path policy seeds each episode from (seed, row, episode count) and RRT* each
  plan from (seed, episode count, step); `seek_policy` sets those counts. A policy holding any other
  random stream (the random baseline's generator runs on across episodes) is not `episode_keyed`: its
  episodes must all be played in order by one process.
"""

from __future__ import annotations

import random
from typing import Any

import numpy as np
import torch
from torch import nn

from herd.policies.binding import unwrap_env
from herd.policies.diffusion_path import DiffusionPathPolicy
from herd.policies.rrt_path import RRTLowLevel
from herd.world.layout import sample_layout

_KEYED = (DiffusionPathPolicy, RRTLowLevel)  # their streams follow the episode count that seek_policy sets
_STREAMS = (torch.Generator, np.random.Generator, np.random.RandomState, random.Random)


def seek_stream(env: Any, seed: int, episode: int) -> None:
    """Make the env's next reset draw episode `episode` of the stream seeded with `seed` (reference protocol)."""
    if episode < 0:
        raise ValueError(f"episode must be >= 0, got {episode}")
    base = unwrap_env(env)
    rng = np.random.RandomState(int(seed))
    for _ in range(episode + 1):
        sample_layout(base.world.config.layout, rng)
    base.replay_episode(rng.get_state())


def episode_keyed(policy: Any) -> bool:
    """True when every random stream in `policy` is keyed by the episode count (seek_policy can place it)."""
    if not isinstance(policy, nn.Module):
        return False  # a plain callable: nothing is known of its state
    for module in policy.modules():
        if isinstance(module, _KEYED):
            continue
        if any(isinstance(value, _STREAMS) for value in vars(module).values()):
            return False
    return True


def seek_policy(policy: Any, episode: int) -> None:
    """Set the policy's per-episode streams to its `episode`-th episode (counted from 0 since its reset)."""
    if episode < 0:
        raise ValueError(f"episode must be >= 0, got {episode}")
    if not isinstance(policy, nn.Module):
        return
    for module in policy.modules():
        if isinstance(module, DiffusionPathPolicy):  # the next episode start moves the count on to `episode`
            module.load_noise_state({"seed": module.seed, "episodes": [episode - 1]})
        elif isinstance(module, RRTLowLevel):
            module.episode, module.step_in_episode = episode - 1, 0

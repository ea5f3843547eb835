"""Seeding: set_seed fixes the sequence of layouts of the following resets, and whole rollouts."""

from __future__ import annotations

import pytest
import torch

from herd.envs import make_env
from herd.world import BoxDeliveryWorld


def test_set_seed_then_resets_follow_the_world_stream():
    env = make_env("large_columns")
    env.set_seed(21)
    got = [env.reset()["observation"] for _ in range(3)]
    world = BoxDeliveryWorld({"layout": "large_columns"})
    want = [world.reset(21)["observation"], world.reset()["observation"], world.reset()["observation"]]
    for g, w in zip(got, want, strict=True):
        assert torch.equal(g, torch.from_numpy(w))
    assert not torch.equal(got[0], got[1])


def test_set_seed_returns_the_next_seed_of_the_chain():
    env = make_env("small_empty")
    nxt = env.set_seed(5)
    assert isinstance(nxt, int) and nxt != 5
    assert env.set_seed(5) == nxt and env.set_seed(5, static_seed=True) == 5


def test_same_seed_same_rollout_and_constructor_seed(fixed_actions):
    a = make_env("small_columns", seed=9).rollout(5, policy=fixed_actions(1), break_when_any_done=False)
    env = make_env("small_columns")
    env.set_seed(9)
    b = env.rollout(5, policy=fixed_actions(1), break_when_any_done=False)
    env.set_seed(9)
    c = env.rollout(5, policy=fixed_actions(1), break_when_any_done=False)
    other = make_env("small_columns", seed=10).rollout(5, policy=fixed_actions(1), break_when_any_done=False)
    for key in ("observation", "state", "robot_pose"):
        assert torch.equal(a["next", key], b["next", key]) and torch.equal(b["next", key], c["next", key])
    assert torch.equal(a["next", "reward"], c["next", "reward"])
    assert not torch.equal(a["observation"][0], other["observation"][0])


def test_bad_seed_is_rejected_when_set():
    env = make_env("small_empty")
    with pytest.raises(ValueError, match="seed"):
        env.set_seed(-1)
    with pytest.raises(ValueError, match="seed"):
        make_env("small_empty", seed=2**32)

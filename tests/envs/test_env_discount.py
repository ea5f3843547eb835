"""Distance-based discount bookkeeping, and the env inside TorchRL's collector, buffer and TD0 estimator."""

from __future__ import annotations

import pytest
import torch
from torchrl.collectors import Collector
from torchrl.data import LazyTensorStorage, ReplayBuffer
from torchrl.objectives.value import TD0Estimator

from herd.envs import DISCOUNT_STEPS_KEY, STEP_KEYS, make_env


def test_steps_to_next_obs_is_robot_distance_over_ministep_size(fixed_actions):
    for ministep, layout in ((2.5, "small_columns"), (4.0, "large_divider")):
        env = make_env(layout, seed=2, ministep_size=ministep)
        r = env.rollout(6, policy=fixed_actions(2), break_when_any_done=False)
        steps, dist = r["next", "steps_to_next_obs"], r["next", "robot_distance"]
        assert torch.allclose(steps, dist / ministep, rtol=1e-6)
        assert (dist > 0).any()
        # the root copy is the previous transition's (zero after a reset), hence DISCOUNT_STEPS_KEY
        assert r["steps_to_next_obs"][0].item() == 0
        assert torch.equal(r["steps_to_next_obs"][1:], steps[:-1])


def test_td0_with_discount_steps_key_uses_gamma_to_the_distance(fixed_actions):
    env = make_env("small_columns", seed=2)
    r = env.rollout(5, policy=fixed_actions(3), break_when_any_done=False)
    estimator = TD0Estimator(gamma=0.99, value_network=None)
    estimator.set_keys(steps_to_next_obs=DISCOUNT_STEPS_KEY)
    next_value = torch.linspace(1.0, 2.0, 5).unsqueeze(-1)
    target = estimator.value_estimate(r, next_value=next_value)
    not_done = (~r["next", "terminated"]).float()
    expected = r["next", "reward"] + 0.99 ** r["next", "robot_distance"].div(2.5) * not_done * next_value
    assert torch.allclose(target, expected, atol=1e-6)
    assert not torch.allclose(expected, r["next", "reward"] + 0.99 * next_value)  # the exponent matters


@pytest.mark.parametrize("low_level", ["spfa", "herd"])
def test_collector_and_replay_buffer_keep_every_step_output(low_level):
    env = make_env("small_empty", seed=0, low_level=low_level)
    # policy None: TorchRL's random policy samples the whole action spec (random waypoints in herd mode)
    collector = Collector(env, None, frames_per_batch=4, total_frames=4, auto_register_policy_transforms=False)
    batch = next(iter(collector))
    collector.shutdown()
    assert batch.batch_size == (4,)
    assert ("waypoints" in batch) == (low_level == "herd")
    for key in (*STEP_KEYS, "observation", "state", "robot_pose", "reward", "done"):
        assert ("next", key) in batch.keys(True), key
    rb = ReplayBuffer(storage=LazyTensorStorage(16), batch_size=3)
    rb.extend(batch)
    sample = rb.sample()
    assert sample["next", "steps_to_next_obs"].shape == (3, 1)
    assert sample["next", "reward_terms", "progress"].shape == (3, 1)

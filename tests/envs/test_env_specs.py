"""Specs, dtypes and the documented shape of every key the env reads or writes."""

from __future__ import annotations

import pytest
import torch
from torchrl.data import Categorical, Composite
from torchrl.envs.utils import check_env_specs

from herd.envs import LAYOUTS, REWARD_TERMS, STEP_KEYS, make_env
from herd.world.layout import MIXED_LAYOUTS

# key: (shape, dtype) of every observation-side output, at reset and under "next" after a step.
OUTPUTS = {
    "observation": ((4, 96, 96), torch.uint8),
    "state": ((24,), torch.float32),
    "robot_pose": ((3,), torch.float32),
    "steps_to_next_obs": ((1,), torch.float32),
    "robot_distance": ((1,), torch.float32),
    "odometry": ((1,), torch.float32),
    "boxes_delivered": ((1,), torch.int64),
    "boxes_total": ((1,), torch.int64),
    "teleports": ((1,), torch.int64),
    "collision": ((1,), torch.bool),
    **{("reward_terms", k): ((1,), torch.float32) for k in REWARD_TERMS},
    "done": ((1,), torch.bool),
    "terminated": ((1,), torch.bool),
    "truncated": ((1,), torch.bool),
}


def test_specs_have_documented_shapes_and_dtypes():
    env = make_env("small_columns", seed=0)
    obs_spec = env.observation_spec
    for key, (shape, dtype) in OUTPUTS.items():
        spec = env.full_done_spec[key] if key in ("done", "terminated", "truncated") else obs_spec[key]
        assert tuple(spec.shape) == shape, key
        assert spec.dtype == dtype, key
    assert "pixels" not in obs_spec
    assert isinstance(env.action_spec, Categorical) and env.action_spec.space.n == 9216
    assert env.action_spec.dtype == torch.int64 and env.action_spec.shape == ()
    assert env.action_keys == ["action"]
    assert tuple(env.reward_spec.shape) == (1,) and env.reward_spec.dtype == torch.float32
    assert env.batch_size == ()


@pytest.mark.parametrize("low_level", ["diffusion", "herd"])
def test_waypoints_join_the_action_spec_when_a_path_can_be_executed(low_level):
    env = make_env("small_empty", seed=0, low_level=low_level)
    spec = env.full_action_spec
    assert isinstance(spec, Composite)
    assert sorted(spec.keys()) == ["action", "waypoints", "waypoints_valid"]
    assert tuple(spec["waypoints"].shape) == (32, 2) and spec["waypoints"].dtype == torch.float32
    assert tuple(spec["waypoints_valid"].shape) == (32,) and spec["waypoints_valid"].dtype == torch.bool
    assert spec["action"].space.n == 9216


def test_reset_and_step_write_every_key_with_its_shape():
    env = make_env("small_columns", seed=0)
    td = env.reset()
    for key, (shape, dtype) in OUTPUTS.items():
        assert tuple(td[key].shape) == shape and td[key].dtype == dtype, key
    for key in STEP_KEYS:  # step-only outputs are zero at reset
        assert (td[key] == 0).all(), key
    td["action"] = torch.tensor(4000)
    nxt = env.step(td)["next"]
    for key, (shape, dtype) in OUTPUTS.items():
        assert tuple(nxt[key].shape) == shape and nxt[key].dtype == dtype, key
    assert tuple(nxt["reward"].shape) == (1,)
    terms = torch.cat([nxt["reward_terms", k] for k in REWARD_TERMS])
    assert torch.allclose(terms.sum(), nxt["reward"].squeeze(), atol=1e-5)
    assert nxt["robot_distance"].item() > 0  # a pixel 4 m away: the robot drove
    assert nxt["odometry"].item() >= nxt["robot_distance"].item() - 0.6
    assert nxt["observation"].max() > 0 and torch.isfinite(nxt["state"]).all()
    assert env.observation_spec.is_in(nxt.select(*env.observation_spec.keys(True, True)))


@pytest.mark.parametrize("layout", LAYOUTS)
def test_check_env_specs_and_short_rollout_for_every_layout(layout, fixed_actions):
    env = make_env(layout, seed=1)
    check_env_specs(env, seed=1)
    rollout = env.rollout(4, policy=fixed_actions(0), break_when_any_done=False)
    assert rollout.batch_size == (4,)
    assert rollout["next", "observation"].shape == (4, 4, 96, 96)
    assert (rollout["next", "boxes_total"].diff(dim=0) >= 0).all()
    assert env.world.layout.name in MIXED_LAYOUTS.get(layout, (layout,))

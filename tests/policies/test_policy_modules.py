"""Every policy is a TensorDict module that env.rollout and a TorchRL collector can drive."""

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.collectors import Collector

from herd.envs import make_env
from herd.policies import RandomGoalPolicy, ScriptedPusherPolicy, make_egreedy_policy, make_qvalue_actor
from herd.world.actions import action_to_goal, goal_to_action


def test_random_goal_policy_is_seeded_and_batched():
    obs = TensorDict(observation=torch.zeros(5, 4, 96, 96, dtype=torch.uint8), batch_size=[5])
    a = RandomGoalPolicy(3)(obs.clone())["action"]
    b = RandomGoalPolicy(3)(obs.clone())["action"]
    c = RandomGoalPolicy(4)(obs.clone())["action"]
    assert a.shape == (5,) and torch.equal(a, b) and not torch.equal(a, c)
    state = torch.get_rng_state()
    RandomGoalPolicy(0)(obs.clone())
    assert torch.equal(state, torch.get_rng_state())  # its draws leave the global RNG alone


def test_random_goal_policy_in_a_collector():
    env = make_env("small_empty", seed=0, inactivity_cutoff=3)
    collector = Collector(env, RandomGoalPolicy(0), frames_per_batch=4, total_frames=8)
    batches = list(collector)
    collector.shutdown()
    assert len(batches) == 2 and batches[0]["action"].shape == (4,)


def test_scripted_pusher_delivers_through_env_rollout():
    env = make_env("small_empty", seed=0, low_level="diffusion")
    td = env.rollout(40, ScriptedPusherPolicy(env), break_when_any_done=True)
    assert int(td["next", "boxes_total"][-1]) >= 1
    valid = td["waypoints_valid"]
    assert valid[:, 0].all() and (valid.sum(-1) >= 2).all()
    start = td["waypoints"][:, 0]
    assert torch.allclose(start, td["robot_pose"][:, :2], atol=0.2)  # each path starts at the robot


def test_scripted_pusher_refuses_an_env_it_cannot_plan_on():
    with pytest.raises(ValueError, match="low_level='diffusion'"):
        ScriptedPusherPolicy(make_env("small_empty", seed=0))


def test_goal_to_action_inverts_action_to_goal():
    rng = np.random.default_rng(0)
    for _ in range(500):
        pose = np.r_[rng.uniform(-1, 1, 2), rng.uniform(-np.pi, np.pi)]
        action = int(rng.integers(9216))
        assert goal_to_action(action_to_goal(action, pose, 100.0, 100.0), pose) == action


def test_egreedy_policy_is_greedy_at_eps_zero_and_random_at_one():
    from herd.models import make_qnet

    torch.manual_seed(0)
    actor = make_qvalue_actor(make_qnet("lite").eval())
    obs = TensorDict(observation=torch.randint(0, 255, (64, 4, 96, 96), dtype=torch.uint8), batch_size=[64])
    greedy = actor(obs.clone())["action"]
    policy, module = make_egreedy_policy(actor, 1.0, 0.0, 10)
    assert (policy(obs.clone())["action"] != greedy).float().mean() > 0.9
    module.step(10)
    assert torch.equal(policy(obs.clone())["action"], greedy)

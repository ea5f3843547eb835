"""HeRD's hierarchical policy: the routing rule, sampling only the rows that need a path, and the envs it runs in."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.collectors import Collector
from torchrl.envs import ParallelEnv, SerialEnv

from herd.envs import make_env, make_parallel_env
from herd.envs.box_delivery import BoxDeliveryEnv
from herd.models import make_qnet
from herd.policies.diffusion_path import DiffusionPathPolicy
from herd.policies.hierarchical import (
    ROUTE_KEY,
    HierarchicalLowLevel,
    ShortestPathRouter,
    bind_env,
    low_levels,
    make_herd_policy,
)
from herd.policies.q_actor import make_qvalue_actor
from herd.policies.registry import load_component
from herd.world.actions import goal_to_action

DIFFUSION = Path(__file__).resolve().parents[2] / "experiments" / "diffusion_paths" / "checkpoint_best"


@pytest.fixture(scope="module")
def path_policy() -> DiffusionPathPolicy:
    return load_component("diffusion", DIFFUSION)


def _scene(box_y: float | None) -> tuple[BoxDeliveryEnv, int]:
    """small_empty with the robot at (-2, 0) facing +x, one box at (0, box_y) (None: no box), and the pixel
    of the goal (2, 0): its shortest path is the straight line y = 0 through x = 0."""
    env = make_env("small_empty", seed=0, low_level="herd")
    env.reset()
    scene = env.world.scene
    for i in reversed(range(len(scene.box_centers()))):
        if box_y is None or i > 0:
            scene.remove_box(i)
    if box_y is not None:
        scene.set_box_pose(0, 0.0, box_y, 0.0)
    scene.set_robot_pose(-2.0, 0.0, 0.0)
    return env, goal_to_action(np.array([2.0, 0.0]), env.world.action_pose())


@pytest.mark.parametrize(
    ("box_y", "pushes"),
    [
        (0.0, True),  # on the path
        (0.35, True),  # its edge 0.13 m from the path: inside the box grown by half its size (0.22 m)
        (-0.35, True),
        (0.5, False),  # its edge 0.28 m away: outside
        (1.5, False),
        (None, False),  # no box at all
    ],
)
def test_routing_rule_on_hand_made_scenes(box_y, pushes):
    env, action = _scene(box_y)
    path = env.world.action_path(action)
    assert np.allclose(path[:, 1], 0.0, atol=0.05) and path[-1, 0] > 1.5  # the straight shortest path
    assert env.shortest_path_pushes(action) is pushes
    assert ShortestPathRouter(env)(torch.tensor([action])).tolist() == [pushes]


class _FixedRouter:
    def __init__(self, answers: list[bool]) -> None:
        self.answers = torch.tensor(answers)

    def __call__(self, actions: torch.Tensor) -> torch.Tensor:
        return self.answers.clone()


def _batch(n: int) -> TensorDict:
    env = make_env("small_empty", seed=3)
    rows = [env.reset() for _ in range(n)]
    td = torch.stack(rows)
    td["action"] = torch.arange(n) * 997 + 4000
    return td


def _counting(path_policy: DiffusionPathPolicy, monkeypatch) -> list[int]:
    calls: list[int] = []
    original = path_policy.paths

    def spy(state, goal, pose, generators):
        calls.append(len(state))
        return original(state, goal, pose, generators)

    monkeypatch.setattr(path_policy, "paths", spy)
    return calls


def test_diffusion_is_not_called_when_every_env_pushes(path_policy, monkeypatch):
    calls = _counting(path_policy, monkeypatch)
    low = HierarchicalLowLevel(path_policy.reset(0), _FixedRouter([True, True, True]))
    out = low(_batch(3))
    assert calls == []
    assert not out["waypoints_valid"].any() and out[ROUTE_KEY].all()
    assert (low.samples, low.calls) == (0, 3)


def test_only_the_rows_that_do_not_push_are_sampled_in_one_batch(path_policy, monkeypatch):
    calls = _counting(path_policy, monkeypatch)
    td = _batch(4)
    out = HierarchicalLowLevel(path_policy.reset(0), _FixedRouter([True, False, True, False]))(td)
    assert calls == [2]  # one call, the two rows that need a path
    assert out["waypoints_valid"].all(-1).tolist() == [False, True, False, True]
    for row in (1, 3):  # each path runs from the robot to the goal of that row's pixel
        assert torch.allclose(out["waypoints"][row, 0], td["robot_pose"][row, :2].round(decimals=2), atol=1e-5)
        assert torch.allclose(out["waypoints"][row, -1], out["goal"][row], atol=1e-5)
    assert (out["waypoints"][[0, 2]] == 0).all()


def test_unbound_policy_says_how_to_bind(path_policy):
    low = HierarchicalLowLevel(path_policy.reset(0))
    with pytest.raises(RuntimeError, match="bind_env"):
        low(_batch(1))


def test_rollout_in_one_env_follows_the_route_each_step(path_policy, monkeypatch):
    """The env executes the shortest path exactly on the steps the policy routed to it, a diffusion path otherwise."""
    torch.manual_seed(0)
    env = make_env("small_columns", seed=5, low_level="herd")
    policy = make_herd_policy(make_qvalue_actor(make_qnet("lite")), path_policy.reset(1), env=env)
    executed: list[tuple[bool, np.ndarray, np.ndarray]] = []
    step = env._step

    def record(td):
        action = int(td["action"])
        shortest = env.world.action_path(action)
        out = step(td)
        executed.append((bool(td[ROUTE_KEY]), shortest, env._last_path))
        return out

    monkeypatch.setattr(env, "_step", record)
    rollout = env.rollout(12, policy, break_when_any_done=False)
    assert rollout.batch_size == (12,)
    routes = [pushes for pushes, _, _ in executed]
    assert low_levels(policy)[0].samples == routes.count(False) > 0
    for pushes, shortest, path in executed:
        if pushes:
            assert np.allclose(path, shortest)
        else:  # the diffusion path: 32 points before feasibility, never the planner's few-corner path
            assert len(path) != len(shortest) or not np.allclose(path, shortest)


def test_parallel_env_collector_asks_each_worker_for_its_own_row(path_policy):
    env = make_parallel_env(2, "small_empty", seed=7, low_level="herd", mp_start_method="fork")
    try:
        policy = make_herd_policy(make_qvalue_actor(make_qnet("lite")), path_policy.reset(0))
        env.reset()
        bind_env(policy, env)
        collector = Collector(env, policy, frames_per_batch=6, total_frames=6)
        batch = next(iter(collector))
        collector.shutdown()
        assert batch.batch_size == (2, 3)
        # each worker's answer is its own world's: the same rooms stepped by hand in one process agree
        serial = SerialEnv(2, lambda: make_env("small_empty", low_level="herd"))
        serial.set_seed(7)
        td = serial.reset()
        td["action"] = batch["action"][:, 0]
        expected = ShortestPathRouter(serial)(td["action"])
        assert batch[ROUTE_KEY][:, 0].tolist() == expected.tolist()
        serial.close()
    finally:
        env.close(raise_if_closed=False)  # the collector's shutdown closed it


def test_parallel_env_workers_answer_for_their_own_row_and_action():
    """Row 1 gets an action whose answer differs from row 0's action in its own room, so a worker that
    answered for another row's action fails this."""
    serial = SerialEnv(2, lambda: make_env("small_empty", low_level="herd"))
    serial.set_seed(7)
    serial.reset()
    row1 = [serial._envs[1].shortest_path_pushes(a) for a in range(0, 9216, 97)]
    assert len(set(row1)) == 2, "the room has no goal whose shortest path pushes (or none that does not)"
    a, b = 97 * row1.index(True), 97 * row1.index(False)
    expected = [serial._envs[0].shortest_path_pushes(a), False]
    serial.close()
    env = make_parallel_env(2, "small_empty", seed=7, low_level="herd", mp_start_method="fork")
    try:
        env.reset()
        assert ShortestPathRouter(env)(torch.tensor([a, b])).tolist() == expected
    finally:
        env.close()


def test_parallel_env_without_row_numbers_is_refused():
    env = ParallelEnv(2, lambda: make_env("small_empty", low_level="herd"), mp_start_method="fork")
    try:
        env.reset()
        with pytest.raises(RuntimeError, match="make_parallel_env"):
            ShortestPathRouter(env)(torch.tensor([10, 20]))
    finally:
        env.close()

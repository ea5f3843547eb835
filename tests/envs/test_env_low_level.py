"""Low-level modes (spfa, diffusion, herd) and one clear ValueError for every kind of bad input."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from herd.envs import MAX_WAYPOINTS, make_env

SEED = 4


def _pad(path: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
    """A path as the (32, 2) waypoints + valid mask a low-level policy writes."""
    wp = torch.zeros(MAX_WAYPOINTS, 2)
    wp[: len(path)] = torch.as_tensor(path, dtype=torch.float32)
    valid = torch.zeros(MAX_WAYPOINTS, dtype=torch.bool)
    valid[: len(path)] = True
    return wp, valid


def _ahead(env, metres: float = 1.0) -> np.ndarray:
    x, y, heading = env.world.robot_pose
    return np.array([x, y]) + metres * np.array([np.cos(heading), np.sin(heading)])


def _actions_by_push(env) -> tuple[int, int]:
    """A pixel whose shortest path pushes a box, and one whose path does not and ends far from _ahead."""
    pushing = free = None
    for a in range(0, 9216, 37):
        if env.shortest_path_pushes(a):
            pushing = a if pushing is None else pushing
        elif np.hypot(*(env.world.goal_from_action(a) - _ahead(env))) > 2.0:
            free = a if free is None else free
        if pushing is not None and free is not None:
            return pushing, free
    raise AssertionError("no pushing / free pixel pair found")


def _step(env, action: int, waypoints=None):
    td = env.reset() if env.world.layout is None else env._last_td
    td = td.clone()
    td["action"] = torch.tensor(action)
    if waypoints is not None:
        td["waypoints"], td["waypoints_valid"] = waypoints
    return env.step(td)["next"]


@pytest.fixture
def envs():
    """The same seeded room under each mode, reset."""
    out = {}
    for mode in ("spfa", "diffusion", "herd"):
        env = make_env("small_columns", seed=SEED, low_level=mode)
        env._last_td = env.reset()
        out[mode] = env
    return out


@pytest.fixture(scope="module")
def diffusion_env():
    """For inputs rejected before the world moves, so one env serves every case."""
    env = make_env("small_columns", seed=SEED, low_level="diffusion")
    env._last_td = env.reset()
    return env


def test_herd_pushes_with_the_shortest_path_and_goes_around_with_the_given_one(envs):
    spfa, herd = envs["spfa"], envs["herd"]
    pushing, free = _actions_by_push(herd)
    ref = _step(spfa, pushing)
    got = _step(herd, pushing)  # no waypoints needed: the box-in-path test picks the shortest path
    assert torch.equal(got["robot_pose"], ref["robot_pose"]) and torch.equal(got["state"], ref["state"])

    herd2 = make_env("small_columns", seed=SEED, low_level="herd")
    herd2._last_td = herd2.reset()
    with pytest.raises(ValueError, match="needs a path"):
        _step(herd2, free)  # no box in the way: the diffusion path is required
    path = np.stack([herd2.world.robot_pose[:2], _ahead(herd2)])  # not towards the pixel's goal
    goal = herd2.world.goal_from_action(free)
    end = _step(herd2, free, _pad(path))["robot_pose"][:2].numpy()
    assert np.hypot(*(end - path[-1])) < 0.7  # it drove the given path ...
    assert np.hypot(*(end - goal)) > 1.3  # ... not the shortest path to the goal


def test_diffusion_executes_the_given_path_and_needs_one(envs):
    env = envs["diffusion"]
    with pytest.raises(ValueError, match="needs a path.*--set env.low_level=spfa"):
        _step(env, 100)
    with pytest.raises(ValueError, match="needs a path"):
        _step(env, 100, (torch.zeros(MAX_WAYPOINTS, 2), torch.zeros(MAX_WAYPOINTS, dtype=torch.bool)))
    target = _ahead(env)
    path = np.stack([env.world.robot_pose[:2], target])
    nxt = _step(env, 100, _pad(path))
    assert np.hypot(*(nxt["robot_pose"][:2].numpy() - target)) < 0.7
    assert nxt["steps_to_next_obs"].item() == pytest.approx(nxt["robot_distance"].item() / 2.5, rel=1e-5)


def test_spfa_ignores_waypoints(envs):
    ref = _step(envs["spfa"], 3000)
    other = make_env("small_columns", seed=SEED, low_level="spfa")
    other._last_td = other.reset()
    junk = (torch.full((MAX_WAYPOINTS, 2), 3.0), torch.ones(MAX_WAYPOINTS, dtype=torch.bool))
    assert torch.equal(_step(other, 3000, junk)["robot_pose"], ref["robot_pose"])


@pytest.mark.parametrize(
    ("action", "waypoints", "match"),
    [
        (9216, None, "0..9215"),
        (-1, None, "0..9215"),
        (torch.tensor([1, 2]), None, "one pixel index"),
        (torch.tensor(3.0), None, "integer pixel index"),
        (5, (torch.zeros(10, 2), torch.ones(10, dtype=torch.bool)), r"shape \(32, 2\)"),
        (5, (torch.zeros(32, 3), torch.ones(32, dtype=torch.bool)), r"shape \(32, 2\)"),
        (5, (torch.zeros(32, 2), torch.ones(32)), "waypoints_valid must be bool"),
        (5, (torch.full((32, 2), float("nan")), torch.ones(32, dtype=torch.bool)), "NaN"),
        (5, (torch.tensor([[0.0, float("inf")]] * 32), torch.ones(32, dtype=torch.bool)), "NaN or infinite"),
        (5, (torch.zeros(32, 2), torch.eye(32, dtype=torch.bool)[0]), "marks 1 point"),
    ],
)
def test_bad_input_raises_one_clear_value_error(diffusion_env, action, waypoints, match):
    td = diffusion_env._last_td.clone()
    td["action"] = action if isinstance(action, torch.Tensor) else torch.tensor(action)
    td["waypoints"], td["waypoints_valid"] = waypoints or _pad(np.zeros((2, 2)))
    with pytest.raises(ValueError, match=match):
        diffusion_env.step(td)


def test_bad_options_raise_value_error():
    with pytest.raises(ValueError, match="low_level"):
        make_env("small_empty", low_level="astar")
    with pytest.raises(ValueError, match="layout"):
        make_env("tiny_room")
    with pytest.raises(ValueError, match="unknown world option"):
        make_env("small_empty", gravity=9.8)
    with pytest.raises(ValueError, match="unknown reward preset"):
        make_env("small_empty", reward="dense")

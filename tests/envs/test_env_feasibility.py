"""The env makes given paths feasible in the world's process (env.feasibility), also inside ParallelEnv workers."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torchrl._utils import seed_generator

from herd.envs import MAX_WAYPOINTS, STEP_KEYS, make_env, make_parallel_env
from herd.envs.specs import FEASIBILITY_KEYS
from herd.world import BoxDeliveryWorld
from herd.world.actions import goal_to_action, path_pushes_box
from herd.world.feasibility import feasible_path, segment_is_free

SEED = 4  # small_columns: a free goal 1.4 m behind a column, for this seed and the next in TorchRL's chain


def _through_column(world: BoxDeliveryWorld) -> tuple[np.ndarray, np.ndarray]:
    """(robot, goal): a free goal right behind a column, the straight line to it blocked, no box on it."""
    layout, robot = world.layout, world.robot_pose[:2].copy()
    for column in layout.columns:
        centre = column.mean(axis=0)
        goal = centre + 1.4 * (centre - robot) / np.hypot(*(centre - robot))
        if abs(goal[0]) > layout.room_length / 2 - 0.8 or abs(goal[1]) > layout.room_width / 2 - 0.8:
            continue
        i, j = world.geom.world_to_pixel(goal)
        if not world.cspaces.free[i, j] or segment_is_free(world.planner, robot, goal):
            continue
        if not path_pushes_box(np.stack([robot, goal]), world.scene.box_vertices()):
            return robot, goal
    raise AssertionError("no free goal behind a column in this room")


def _straight(start: np.ndarray, goal: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
    """32 waypoints on the straight line, as a policy that ignores obstacles would draw them."""
    return torch.as_tensor(np.linspace(start, goal, MAX_WAYPOINTS), dtype=torch.float32), torch.ones(
        MAX_WAYPOINTS, dtype=torch.bool
    )


def _step_spied(env, waypoints, action: int | None = None):
    """One env step; also returns the world's own StepResult (the path it followed, collision_any)."""
    world, results = env.world, []
    original = world.step

    def spy(*args, **kwargs):
        results.append(original(*args, **kwargs))
        return results[-1]

    world.step = spy
    try:
        td = env._last_td.clone()
        td["waypoints"], td["waypoints_valid"] = waypoints
        td["action"] = torch.tensor(
            goal_to_action(waypoints[0][-1].numpy(), world.action_pose()) if action is None else action
        )
        nxt = env.step(td)["next"]
    finally:
        world.step = original
    return nxt, results[0]


def _env(feasibility: bool | None = None, low_level: str = "diffusion", seed: int = SEED):
    kwargs = {} if feasibility is None else {"feasibility": feasibility}
    env = make_env("small_columns", seed=seed, low_level=low_level, **kwargs)
    env._last_td = env.reset()
    return env


def test_a_straight_path_through_a_column_is_made_feasible_and_never_collides():
    env = _env()  # feasibility on by default
    assert env.world.config.feasibility is True
    robot, goal = _through_column(env.world)
    raw = _straight(robot, goal)
    given = raw[0].numpy().astype(np.float64)
    given[0] = robot  # what the env does first
    expected = feasible_path(env.world, given)
    nxt, res = _step_spied(env, raw)
    assert not res.collision_any and not nxt["collision"].item()  # never inside a static, flag false
    assert res.stop_reason == "finished" and np.hypot(*(res.obs["robot_pose"][:2] - goal)) < 0.6
    assert np.array_equal(res.path[0], robot)  # waypoint 0 is the exact robot position
    assert np.array_equal(res.path, expected.path) and np.allclose(res.path[-1], goal)
    counts = {k: nxt[k].item() for k in FEASIBILITY_KEYS}
    assert counts["projected_waypoints"] == expected.projected > 0
    assert counts["pruned_waypoints"] == expected.pruned + expected.dropped > 0
    assert counts["repaired_segments"] == expected.repaired > 0
    assert counts["blocked_segments"] == 0
    assert all(segment_is_free(env.world.planner, a, b) for a, b in zip(expected.path, expected.path[1:], strict=False))


def test_with_feasibility_off_the_raw_path_drives_into_the_column():
    env = _env(feasibility=False)
    robot, goal = _through_column(env.world)
    raw = _straight(robot, goal)
    nxt, res = _step_spied(env, raw)
    assert np.array_equal(res.path, raw[0].numpy().astype(np.float64))  # executed as given
    assert res.collision_any and res.stop_reason == "collision"
    assert all(nxt[k].item() == 0 for k in FEASIBILITY_KEYS)


def test_waypoint_0_is_moved_to_the_robot_only_with_feasibility_on():
    for feasibility in (True, False):
        env = _env(feasibility=feasibility)
        robot = env.world.robot_pose[:2].copy()
        wp = torch.zeros(MAX_WAYPOINTS, 2)
        wp[0] = torch.as_tensor(robot + 0.2, dtype=torch.float32)  # a policy's start 0.28 m off
        wp[1] = torch.as_tensor(robot + np.array([0.0, 0.5]) * np.sign(-robot[1] or 1.0), dtype=torch.float32)
        valid = torch.zeros(MAX_WAYPOINTS, dtype=torch.bool)
        valid[:2] = True
        _, res = _step_spied(env, (wp, valid), action=4000)
        first = robot if feasibility else wp[0].numpy().astype(np.float64)
        assert np.array_equal(res.path[0], first), feasibility


def test_the_counts_are_zero_at_reset_and_when_no_given_path_runs():
    env = _env(low_level="spfa")
    td = env._last_td
    for key in FEASIBILITY_KEYS:
        assert key in STEP_KEYS and td[key].dtype == torch.int64 and tuple(td[key].shape) == (1,)
        assert td[key].item() == 0
    td["action"] = torch.tensor(4000)
    nxt = env.step(td)["next"]
    assert all(nxt[k].item() == 0 for k in FEASIBILITY_KEYS)
    assert env.observation_spec.is_in(nxt.select(*env.observation_spec.keys(True, True)))


def test_herd_runs_the_pipeline_on_the_given_path_when_the_shortest_path_does_not_push():
    env = _env(low_level="herd")
    robot, goal = _through_column(env.world)
    action = goal_to_action(goal, env.world.action_pose())
    assert not env.shortest_path_pushes(action)  # so the given path is the one executed
    nxt, res = _step_spied(env, _straight(robot, goal), action=action)
    assert nxt["repaired_segments"].item() > 0 and not res.collision_any


@pytest.mark.parametrize("feasibility", [True, False])
def test_parallel_workers_make_their_own_paths_feasible(feasibility):
    """The parent sends plain tensors; each worker runs the pipeline on its own world's c-spaces."""
    mirrors = []
    for seed in (SEED, seed_generator(SEED)):  # the worlds the two workers will reset to
        world = BoxDeliveryWorld({"layout": "small_columns"})
        world.reset(seed)
        mirrors.append(world)
    ends = [_through_column(w) for w in mirrors]
    env = make_parallel_env(
        2,
        "small_columns",
        seed=SEED,
        low_level="diffusion",
        feasibility=feasibility,
        physics={"collision_flag": "any"},  # the env's flag: inside a static at any physics step
        mp_start_method="fork",
    )
    try:
        td = env.reset()
        assert np.allclose(td["robot_pose"][:, :2].numpy(), [start for start, _ in ends], atol=1e-5)
        paths = [_straight(start, goal) for start, goal in ends]
        td["waypoints"] = torch.stack([wp for wp, _ in paths])
        td["waypoints_valid"] = torch.stack([valid for _, valid in paths])
        td["action"] = torch.tensor(
            [goal_to_action(g, w.action_pose()) for (_, g), w in zip(ends, mirrors, strict=True)]
        )
        nxt = env.step(td)["next"]
    finally:
        env.close()
    collided = nxt["collision"].squeeze(-1).tolist()
    repaired = nxt["repaired_segments"].squeeze(-1).tolist()
    if feasibility:
        assert collided == [False, False] and min(repaired) > 0
        for k, (_, goal) in enumerate(ends):
            assert np.hypot(*(nxt["robot_pose"][k, :2].numpy() - goal)) < 0.6
    else:
        assert collided == [True, True] and repaired == [0, 0]

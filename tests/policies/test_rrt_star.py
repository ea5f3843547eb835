"""The RRT* baseline: the planner on hand-made grids (walls, boxes, push costs, seeds, bad endpoints) and the
`rrt` policy type in a small room, end to end."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from herd.envs import make_env
from herd.policies.binding import bind_env, required_low_level
from herd.policies.hierarchical import ROUTE_KEY
from herd.policies.registry import load_policy
from herd.policies.rrt_path import RRTLowLevel
from herd.policies.rrt_star import OccupancyGrid, PlanningError, RRTStar, RRTStarSettings, resample_path
from herd.world.actions import goal_to_action
from herd.world.grid import MapGeometry

HERD = Path(__file__).resolve().parents[2] / "experiments" / "tables_60k" / "runs" / "herd_seed0" / "checkpoints"


def _grid(wall: bool = True, half: float = 2.0) -> OccupancyGrid:
    """A free 4 x 4 m square (10 x 10 m map), with a wall x in [-0.2, 0.2], y < 1 that blocks y = 0."""
    geom = MapGeometry.for_room(10.0, 10.0)
    i, j = np.mgrid[: geom.rows, : geom.cols]
    centres = geom.pixel_to_world(np.stack([i, j], axis=-1) + 0.5)
    x, y = centres[..., 0], centres[..., 1]
    free = (np.abs(x) < half) & (np.abs(y) < half)
    if wall:
        free &= ~((np.abs(x) < 0.2) & (y < 1.0))
    return OccupancyGrid(free, geom)


def _densely_free(grid: OccupancyGrid, path: np.ndarray, spacing: float = 0.01) -> bool:
    """Every point of the polyline, every `spacing` m, in a free pixel."""
    for a, b in zip(path[:-1], path[1:], strict=True):
        t = np.linspace(0.0, 1.0, max(2, int(np.ceil(np.hypot(*(b - a)) / spacing)) + 1))[:, None]
        if not grid.free_at(a + t * (b - a)).all():
            return False
    return True


def test_path_goes_around_a_wall_that_blocks_the_straight_line():
    grid = _grid()
    start, goal = np.array([-1.5, 0.0]), np.array([1.5, 0.0])
    assert not _densely_free(grid, np.stack([start, goal]))  # the straight line hits the wall
    tic = time.perf_counter()
    result = RRTStar(grid).plan(start, goal, rng=0)
    assert time.perf_counter() - tic < 1.0
    assert result.reached and result.iterations < 5000
    assert np.array_equal(result.nodes[0], start) and np.array_equal(result.nodes[-1], goal)
    assert _densely_free(grid, result.nodes)
    assert result.nodes[:, 1].max() > 1.0  # over the wall's end at y = 1
    wp = result.waypoints
    assert wp.shape == (32, 2) and np.array_equal(wp[0], start) and np.array_equal(wp[-1], goal)
    assert grid.free_at(wp).all()  # the resampled points lie on the tree path
    arc = np.hypot(*np.diff(result.nodes, axis=0).T).sum() / 31  # evenly spaced along the path: chords <= arc
    assert (np.hypot(*np.diff(wp, axis=0).T) <= arc + 1e-9).all()


@pytest.mark.parametrize(("step", "tolerance", "factor"), [(0.15, None, 2.0), (0.1, 0.3, 1.0)])
def test_edges_respect_the_step_and_the_goal_link_the_tolerance(step, tolerance, factor):
    """A new node is at most one step from its nearest node; its parent (and a rewired child) at most the
    rewiring radius, factor x step; the goal is linked from a node within the tolerance."""
    settings = RRTStarSettings(step=step, goal_tolerance=tolerance, rewire_radius_factor=factor)
    result = RRTStar(_grid(), settings).plan([-1.5, -1.0], [1.5, -1.0], rng=3)
    edges = np.hypot(*np.diff(result.nodes, axis=0).T)
    assert result.reached
    assert (edges[:-1] <= factor * step + 1e-9).all()
    assert edges[-1] <= settings.tolerance + 1e-9
    if factor == 2.0:
        assert edges.max() > step  # rewiring does make longer edges


def test_same_seed_same_path_other_seed_other_path():
    planner = RRTStar(_grid())
    a = planner.plan([-1.5, 0.0], [1.5, 0.0], rng=7)
    b = planner.plan([-1.5, 0.0], [1.5, 0.0], rng=np.random.default_rng(7))
    c = planner.plan([-1.5, 0.0], [1.5, 0.0], rng=8)
    assert np.array_equal(a.nodes, b.nodes) and a.iterations == b.iterations
    assert not np.array_equal(a.nodes, c.nodes)


def test_a_start_or_goal_in_an_obstacle_is_a_clear_error():
    planner = RRTStar(_grid())
    with pytest.raises(PlanningError, match=r"start \(0\.000, 0\.000\) lies outside the free configuration space"):
        planner.plan([0.0, 0.0], [1.5, 0.0])
    with pytest.raises(PlanningError, match="goal"):
        planner.plan([-1.5, 0.0], [3.0, 0.0])  # outside the room
    boxes = RRTStar(_grid(wall=False), RRTStarSettings(boxes="obstacle"))
    with pytest.raises(PlanningError, match="start .* inside box 0's disc"):
        boxes.plan([-1.5, 0.0], [1.5, 0.0], boxes=[[-1.0, 0.0]])


def test_obstacle_mode_keeps_clear_of_the_boxes_discs():
    settings = RRTStarSettings(boxes="obstacle")
    box = np.array([[0.0, 0.0]])
    result = RRTStar(_grid(wall=False), settings).plan([-1.8, 0.0], [1.8, 0.0], rng=1, boxes=box)
    assert result.reached
    nodes = result.nodes
    d = [_segment_distance(box[0], a, b) for a, b in zip(nodes[:-1], nodes[1:], strict=True)]
    assert min(d) > settings.box_radius + settings.robot_radius


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    t = np.clip(np.dot(p - a, b - a) / max(np.dot(b - a, b - a), 1e-18), 0.0, 1.0)
    return float(np.hypot(*(a + t * (b - a) - p)))


@pytest.mark.parametrize(
    ("box", "receptacle", "factor"),
    [
        ([0.0, 0.0], [3.0, 0.0], 0.5),  # the edge pushes the box towards the receptacle: half its length
        ([0.0, 0.0], [-3.0, 0.0], 50.0),  # away from it: 50 times
        ([0.0, 1.5], [3.0, 0.0], 1.0),  # too far from the edge to be pushed
    ],
)
def test_the_authors_push_costs_weight_an_edge_near_a_box(box, receptacle, factor):
    settings = RRTStarSettings(goal_sample_rate=1.0)  # one iteration: the goal itself, 0.1 m away
    result = RRTStar(_grid(wall=False), settings).plan([-0.3, 0.0], [-0.2, 0.0], 0, [box], receptacle)
    assert result.iterations == 1 and result.nodes.shape == (2, 2)
    assert result.cost == pytest.approx(0.1 * factor)


def test_resample_keeps_the_ends_and_spacing():
    out = resample_path(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), 5)
    assert np.allclose(out, [[0, 0], [0.5, 0], [1, 0], [1, 0.5], [1, 1]])
    assert np.allclose(resample_path(np.array([[2.0, 1.0]]), 3), [[2, 1]] * 3)


def test_grid_points_map_to_the_worlds_pixels():
    """The three lookups agree with the world's own world_to_pixel on the map."""
    grid = _grid()
    pts = np.random.default_rng(0).uniform(grid.lo, grid.hi, size=(500, 2))
    ij = grid.geom.world_to_pixel(pts)
    expected = grid.free[ij[:, 0], ij[:, 1]]
    assert expected.any() and not expected.all()
    assert np.array_equal(grid.free_at(pts), expected)
    assert np.array_equal(grid.free_in_box(pts[:, 0], pts[:, 1]), expected)
    assert [grid.point_free(x, y) for x, y in pts] == expected.tolist()
    assert not grid.free_at(np.array([100.0, 0.0]))  # outside the map: blocked, no index error


# --- the `rrt` policy type ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def rrt_policy(one_torch_thread):
    return load_policy(HERD / "best", policy_type="rrt")  # a HeRD run: its diffusion source is not needed


def test_the_rrt_policy_type_plays_a_short_episode_end_to_end(rrt_policy):
    policy = rrt_policy.module
    assert rrt_policy.type == "rrt" and set(rrt_policy.sources) == {"qnet"}
    assert required_low_level(policy) == "herd"
    env = make_env(rrt_policy.config, layout="small_empty", low_level="herd", seed=2)
    bind_env(policy, env)
    td = env.rollout(4, policy, break_when_any_done=True)
    assert td.batch_size[0] == 4 and td["waypoints"].shape[1:] == (32, 2)
    pushes = td[ROUTE_KEY]
    assert pushes.any() and not pushes.all()  # this room and Q-network take both routes in 4 steps
    assert policy[-1].planned == int((~pushes).sum()) and policy[-1].reached == policy[-1].planned
    for step in range(td.batch_size[0]):
        valid, pushes = td["waypoints_valid"][step], bool(td[ROUTE_KEY][step])
        assert bool(valid.any()) is not pushes  # a path exactly where the shortest path does not push
        if not pushes:
            wp = td["waypoints"][step]
            assert torch.allclose(wp[0], td["robot_pose"][step, :2], atol=1e-4)
            assert torch.allclose(wp[-1], td["goal"][step], atol=1e-4)


def test_a_free_path_is_planned_and_a_push_is_left_to_the_env():
    env = make_env("small_empty", seed=0, low_level="herd")
    env.reset()
    scene = env.world.scene
    for i in reversed(range(1, len(scene.box_centers()))):
        scene.remove_box(i)
    scene.set_box_pose(0, 0.0, 0.0, 0.0)  # on the straight line (-2, 0) -> (2, 0)
    scene.set_robot_pose(-2.0, 0.0, 0.0)
    low = RRTLowLevel(seed=0, env=env)
    push = goal_to_action(np.array([2.0, 0.0]), env.world.action_pose())
    td = low(_td(env, push))
    assert bool(td[ROUTE_KEY]) and not td["waypoints_valid"].any() and low.planned == 0
    free = goal_to_action(np.array([-2.0, 1.8]), env.world.action_pose())  # away from the box
    td = low(_td(env, free))
    assert not bool(td[ROUTE_KEY]) and td["waypoints_valid"].all() and low.planned == 1
    wp = td["waypoints"].numpy()
    assert np.allclose(wp[0], [-2.0, 0.0], atol=1e-5) and np.allclose(wp[-1], td["goal"].numpy(), atol=1e-5)
    out = env.step(td)["next"]
    assert int(out["blocked_segments"]) == 0
    with pytest.raises(ValueError, match="low_level='herd'"):
        RRTLowLevel(env=make_env("small_empty", seed=0, low_level="diffusion"))


def _td(env, action: int) -> TensorDict:
    """The step input for `action` in the scene as it is now (env.reset() would draw a new room)."""
    return TensorDict({"action": torch.tensor(action), "robot_pose": torch.from_numpy(env.world.robot_pose.copy())})

"""Bench-Push's task-driven metrics and issue 20's diagnostics: each against a hand-computed episode, then the
tracker on the world and through run_episodes."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from herd.evaluation.episode_tracker import DIAGNOSTIC_COLUMNS, EpisodeTracker
from herd.evaluation.task_metrics import (
    TASK_COLUMNS,
    efficiency,
    effort,
    mst_length,
    nearest_polygon_point,
    success_rate,
)
from herd.world.rewards import TERMS

# a 1 m square receptacle at [2, 3] x [2, 3]; the robot starts at the origin
RECEPTACLE = np.array([(2.0, 2.0), (2.0, 3.0), (3.0, 3.0), (3.0, 2.0)])
ROBOT = np.array([0.0, 0.0])
STARTS = np.array([(2.0, 0.0), (0.0, 2.5)])  # nearest receptacle points (2, 2) and (2, 2.5), both 2 m away


def test_the_mst_of_a_unit_square_is_three_sides():
    assert mst_length(np.array([(0, 0), (1, 0), (1, 1), (0, 1)])) == pytest.approx(3.0)
    assert mst_length(np.array([(0, 0), (3, 4)])) == pytest.approx(5.0)
    assert mst_length(np.zeros((1, 2))) == 0.0 and mst_length(np.zeros((0, 2))) == 0.0


def test_the_mst_takes_the_short_edges_not_the_visiting_order():
    # a star: the centre first in the list or last, the tree is the four spokes (4), not a chain
    star = np.array([(1, 0), (0, 1), (-1, 0), (0, -1), (0, 0)])
    assert mst_length(star) == pytest.approx(4.0)
    assert mst_length(star[::-1]) == pytest.approx(4.0)


def test_the_nearest_receptacle_point_is_on_its_edge_or_the_point_itself_inside():
    assert nearest_polygon_point(np.array([2.0, 0.0]), RECEPTACLE) == pytest.approx([2.0, 2.0])
    assert nearest_polygon_point(np.array([0.0, 2.5]), RECEPTACLE) == pytest.approx([2.0, 2.5])
    assert nearest_polygon_point(np.array([4.0, 4.0]), RECEPTACLE) == pytest.approx([3.0, 3.0])
    assert nearest_polygon_point(np.array([2.4, 2.6]), RECEPTACLE) == pytest.approx([2.4, 2.6])


def test_success_rate_is_the_fraction_of_boxes_delivered():
    assert success_rate(1, 2) == 0.5 and success_rate(10, 10) == 1.0 and success_rate(0, 0) == 0.0


def test_efficiency_is_the_mst_over_odometry():
    # box 0 delivered: tree (0,0)-(2,0)-(2,2), 2 + 2 = 4 m; odometry 8 m
    assert efficiency(ROBOT, STARTS[:1], RECEPTACLE, 8.0) == pytest.approx(0.5)
    # both: (0,0)-(2,0) 2, (2,0)-(2,2) 2, (2,2)-(2,2.5) 0.5, (2,2.5)-(0,2.5) 2 = 6.5 m
    assert efficiency(ROBOT, STARTS, RECEPTACLE, 13.0) == pytest.approx(0.5)
    assert efficiency(ROBOT, np.zeros((0, 2)), RECEPTACLE, 8.0) == 0.0  # nothing delivered
    assert efficiency(ROBOT, STARTS, RECEPTACLE, 0.0) == 0.0  # no distance


def test_effort_weighs_the_needed_pushing_against_all_pushing():
    areas = np.array([0.25, 0.25])
    moved = np.array([3.0, 1.0])  # box 0 (delivered) moved 3 m, box 1 (not delivered) 1 m
    got = effort(STARTS, np.array([True, False]), moved, areas, RECEPTACLE, 8.0)
    assert got == pytest.approx((8.0 + 0.25 * 2.0) / (8.0 + 0.25 * 3.0 + 0.25 * 1.0))  # 8.5 / 9
    assert effort(STARTS, np.array([False, False]), np.zeros(2), areas, RECEPTACLE, 0.0) == 0.0  # nothing moved
    with pytest.raises(ValueError, match="one value per box"):
        effort(STARTS, np.array([True]), moved, areas, RECEPTACLE, 8.0)


class _Body:
    def __init__(self, xy):
        self.position = tuple(xy)


class _Scene:
    """The few scene accessors the tracker reads; `remove` drops a box as the world's delivery does."""

    def __init__(self, centres):
        self.boxes = [_Body(c) for c in centres]
        self.box_ids = list(range(len(centres)))

    def box_centers(self):
        return np.array([b.position for b in self.boxes], dtype=float).reshape(-1, 2)

    def remove(self, box_id):
        i = self.box_ids.index(box_id)
        self.boxes.pop(i), self.box_ids.pop(i)


def _world(scene):
    """A stand-in for BoxDeliveryWorld with what the tracker reads: a 10 m room, the robot at the origin."""
    layout = SimpleNamespace(receptacle=RECEPTACLE, room_length=10.0, room_width=10.0)
    config = SimpleNamespace(
        reward=SimpleNamespace(non_movement_dist=0.05), controller=SimpleNamespace(waypoint_moving_threshold=0.6)
    )
    return SimpleNamespace(scene=scene, robot_pose=np.array([0.0, 0.0, 0.0]), layout=layout, config=config)


def _next(odometry, chord, **terms):
    return {"odometry": odometry, "robot_distance": chord, "reward_terms": {t: terms.get(t, 0.0) for t in TERMS}}


CENTRE, CORNER = 48 * 96 + 48, 0  # the robot's own pixel (goal 0 m away) and the map's corner (7.07 m)


def test_the_tracker_gives_the_hand_computed_episode():
    """Two boxes; step 1 moves both, step 2 delivers box 0 (its motion up to removal counts)."""
    scene = _Scene(STARTS)
    tracker = EpisodeTracker(_world(scene))
    tracker.before_step({"action": CORNER})
    scene.boxes[0].position, scene.boxes[1].position = (2.0, 1.0), (0.5, 2.5)  # 1 m and 0.5 m
    tracker.after_step(_next(3.0, 2.5, progress=0.3, step_distance=-0.06))
    tracker.before_step({"action": CENTRE})
    scene.boxes[0].position = (2.5, 2.5)  # 0.5, 1.5 further: sqrt(2.5) m, then delivered
    scene.remove(0)
    tracker.after_step(_next(5.0, 0.01, progress=0.1, delivery=1.0, non_movement=-0.25))
    cols = tracker.columns()
    assert tuple(cols) == (*TASK_COLUMNS, *DIAGNOSTIC_COLUMNS)
    assert cols["success_rate"] == 0.5
    assert cols["efficiency"] == pytest.approx(4.0 / 8.0)
    area = 0.44**2
    moved = 1.0 + math.sqrt(2.5) + 0.5
    assert cols["effort"] == pytest.approx((8.0 + area * 2.0) / (8.0 + area * moved))
    assert cols["reward_progress"] == pytest.approx(0.4) and cols["reward_delivery"] == 1.0
    assert (cols["reward_step_distance"], cols["reward_non_movement"], cols["reward_collision"]) == (-0.06, -0.25, 0)
    assert cols["stall_steps"] == 1  # step 2's 0.01 m chord
    assert cols["near_goal_steps"] == 1  # step 2's own pixel; step 1's corner is 7 m away


def test_a_goal_clipped_to_the_wall_counts_as_near():
    """The corner pixel from a robot 0.3 m from two walls: its goal is clipped to within the arrival radius."""
    world = _world(_Scene(np.zeros((0, 2))))
    world.robot_pose = np.array([4.7, 4.7, 0.0])  # facing +x: the corner pixel is ahead-left, out of the room
    tracker = EpisodeTracker(world)
    tracker.before_step({"action": CORNER})
    tracker.after_step(_next(0.0, 0.0))
    assert tracker.columns()["near_goal_steps"] == 1


def test_the_tracker_counts_a_delivered_box_up_to_its_removal_in_the_real_world():
    """A box pushed into the receptacle: the tracker's displacements sum to the world's own figure."""
    from herd.world import BoxDeliveryWorld

    world = BoxDeliveryWorld({"layout": "small_empty"}, seed=0)
    world.reset()
    scene = world.scene
    while len(scene.boxes) > 2:
        scene.remove_box(len(scene.boxes) - 1)
    scene.teleport_box(0, np.array([2.5, 1.75]))
    scene.teleport_box(1, np.array([-3.0, -3.0]))  # out of the way
    world._box_dist = world._box_distances()
    scene.set_robot_pose(1.2, 1.75, 0.0)
    tracker = EpisodeTracker(world)
    tracker.before_step({})  # no pixel: the step follows a path
    r = world.step(path=np.array([[1.2, 1.75], [5.0, 1.75]]))
    tracker.after_step({"odometry": r.odometry, "robot_distance": r.robot_distance, "reward_terms": r.reward_terms})
    assert r.boxes_delivered == 1 and list(tracker.delivered) == [True, False]
    assert tracker.moved.sum() == pytest.approx(r.box_displacement, abs=1e-9)
    assert tracker.moved[0] > 0.5  # pushed in, not left where it was
    cols = tracker.columns()
    assert cols["success_rate"] == 0.5  # one of the two boxes the episode started with
    assert cols["efficiency"] > 0 and 0 < cols["effort"] <= 1


def test_a_short_real_episode_has_the_task_columns_in_range():
    from herd.evaluation.episodes import run_episodes, summarise
    from herd.policies import RandomGoalPolicy

    cfg = {"env": {"layout": "small_empty", "inactivity_cutoff": 3}}
    (row,) = run_episodes(RandomGoalPolicy(0), cfg, "small_empty", episodes=1, seed=1)
    keys = list(row)
    assert keys[: keys.index("success") + 1] == [
        *("policy", "layout", "episode", "layout_id", "boxes", "distance", "odometry", "steps", "reward", "success")
    ]  # the old columns first, in their order
    assert 0.0 <= row["success_rate"] <= 1.0 and row["success_rate"] == row["boxes"] / 10
    assert 0.0 <= row["efficiency"] <= 1.5  # an MST is no bound on a pushing route, but near one
    assert 0.0 < row["effort"] <= 1.0  # the robot drove: its own term is above 0
    assert all(type(row[k]) is float for k in TASK_COLUMNS)  # plain floats: csv and json write them alike
    assert keys[-len(DIAGNOSTIC_COLUMNS) :] == list(DIAGNOSTIC_COLUMNS)
    assert sum(row[f"reward_{t}"] for t in TERMS) == pytest.approx(row["reward"], abs=1e-5)
    assert 0 <= row["stall_steps"] <= row["steps"] and 0 <= row["near_goal_steps"] <= row["steps"]
    s = summarise([row])["policy"]["small_empty"]
    assert s["effort_mean"] == row["effort"] and s["effort_std"] == 0.0
    assert list(s).index("odometry_mean") == list(s).index("distance_std") + 1  # beside distance
    assert s["stall_steps_mean"] == row["stall_steps"] and "reward_progress_mean" in s


def test_the_tables_show_the_task_metrics_only_when_asked_and_a_dash_for_older_episodes():
    from pathlib import Path

    from herd.evaluation.paper_tables import CSV_FIELDS, RunPlan, csv_text, markdown, pool, table_rows

    def plan(name: str, rows: list[dict]) -> RunPlan:
        config = {"name": name, "seed": 0, "env": {"layout": "large_mixed"}}
        return RunPlan(Path(name), Path("c"), config, ["small_empty"], Path("e"), rows=rows)

    new = [{"layout": "small_empty", "boxes": "5", "distance": "100", "success_rate": "0.5", "efficiency": "0.2",
            "effort": "0.4"}, {"layout": "small_empty", "boxes": "7", "distance": "120", "success_rate": "0.7",
            "efficiency": "0.4", "effort": "0.6"}]  # fmt: skip
    old = [{"layout": "small_empty", "boxes": "9", "distance": "90"}]  # held from before the columns
    pooled = pool([plan("herd", new), plan("sam", old)])
    assert pooled["herd"]["small_empty"]["efficiency_mean"] == pytest.approx(0.3)
    assert pooled["herd"]["small_empty"]["effort_std"] == pytest.approx(0.1)
    assert "efficiency_mean" not in pooled["sam"]["small_empty"]

    plain = table_rows(pooled, ("sam", "herd"), ("small_empty",))
    assert "efficiency_mean" not in plain[0] and csv_text(plain).splitlines()[0] == ",".join(CSV_FIELDS)
    assert "efficiency" not in markdown("T", plain, [], 2, 1)  # the default table is the paper's

    rows = table_rows(pooled, ("sam", "herd"), ("small_empty",), task_metrics=True)
    head = csv_text(rows, task_metrics=True).splitlines()[0].split(",")
    assert head[: len(CSV_FIELDS)] == list(CSV_FIELDS) and head[-2:] == ["effort_mean", "effort_std"]
    text = markdown("T", rows, [], 2, 1, task_metrics=True)
    assert "| success rate | efficiency | effort |" in text
    assert "| 0.60 ± 0.10 | 0.30 ± 0.10 | 0.50 ± 0.10 |" in text  # HeRD
    assert text.splitlines()[4].endswith("| - | - | - |")  # SAM's older episodes

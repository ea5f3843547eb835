"""The evaluation summary: paper-format means and the split into successful and failed episodes."""

import math

from herd.evaluation.episodes import summarise, table


def _row(episode, boxes, distance, success):
    return {
        "policy": "dqn",
        "layout": "small_empty",
        "episode": episode,
        "boxes": boxes,
        "distance": distance,
        "odometry": distance,
        "steps": 10,
        "reward": 1.0,
        "success": success,
    }


def test_success_rate_and_the_distance_of_successful_and_failed_episodes():
    rows = [_row(0, 10, 200.0, 1), _row(1, 10, 100.0, 1), _row(2, 7, 600.0, 0)]
    s = summarise(rows)["dqn"]["small_empty"]
    assert math.isclose(s["success_rate"], 2 / 3)
    assert s["distance_success_mean"] == 150.0 and s["distance_failed_mean"] == 600.0
    assert math.isclose(s["distance_mean"], 300.0) and math.isclose(s["boxes_mean"], 9.0)
    assert "| 67% | 150.0 / 600.0 |" in table(summarise(rows))


def test_no_failed_episode_shows_a_dash_and_rows_without_success_keep_the_old_columns():
    s = summarise([_row(0, 10, 120.0, 1)])
    assert s["dqn"]["small_empty"]["distance_failed_mean"] is None
    assert "| 100% | 120.0 / - |" in table(s)
    old = [{k: v for k, v in _row(0, 10, 120.0, 1).items() if k != "success"}]
    assert "success_rate" not in summarise(old)["dqn"]["small_empty"]


def test_an_episode_ended_by_inactivity_is_not_a_success():
    from herd.evaluation.episodes import run_episodes
    from herd.policies import RandomGoalPolicy

    cfg = {"env": {"layout": "small_empty", "inactivity_cutoff": 2}}
    rows = run_episodes(RandomGoalPolicy(0), cfg, "small_empty", episodes=1, seed=1)
    assert rows[0]["success"] == 0 and rows[0]["steps"] == 2 and rows[0]["boxes"] < 10


def test_layout_digest_names_the_room_and_differs_between_rooms():
    from herd.evaluation.episodes import layout_digest
    from herd.world import BoxDeliveryWorld

    world = BoxDeliveryWorld({"layout": "small_columns"}, seed=3)
    world.reset()
    first = layout_digest(world.layout)
    world.reset(seed=3)
    assert layout_digest(world.layout) == first
    world.reset(seed=4)
    assert layout_digest(world.layout) != first

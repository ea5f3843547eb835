"""herd.evaluation.step_ratios: chord distance per box = steps per box x metres per step, from episodes.csv rows."""

import math

import pytest

from herd.evaluation.step_ratios import RATIOS, step_ratios


def episode(boxes, steps, distance, odometry, stall=0, near=0, collision=0.0):
    return {
        "boxes": str(boxes),
        "steps": str(steps),
        "distance": str(distance),
        "odometry": str(odometry),
        "stall_steps": str(stall),
        "near_goal_steps": str(near),
        "reward_collision": str(collision),
    }


def test_ratios_are_of_sums_so_the_long_episode_weighs_more():
    r = step_ratios(
        [episode(10, 100, 200.0, 250.0, stall=5, near=10, collision=-5.0), episode(0, 50, 20.0, 30.0)], -0.25
    )
    assert tuple(r) == RATIOS
    assert r["boxes"] == 5.0
    assert r["steps per box"] == 15.0
    assert r["m per step"] == pytest.approx(220 / 150)
    assert r["m per box"] == pytest.approx(22.0)
    assert r["m per box"] == pytest.approx(r["steps per box"] * r["m per step"])
    assert r["odometry per box"] == pytest.approx(28.0)
    assert r["chord / odometry"] == pytest.approx(220 / 280)
    assert r["collision share"] == pytest.approx(20 / 150)
    assert r["stall share"] == pytest.approx(5 / 150)
    assert r["near-goal share"] == pytest.approx(10 / 150)


def test_no_box_delivered_gives_nan_per_box_not_a_crash():
    r = step_ratios([episode(0, 100, 50.0, 60.0)], -0.25)
    assert math.isnan(r["steps per box"]) and math.isnan(r["m per box"])
    assert r["m per step"] == 0.5


@pytest.mark.parametrize("penalty", [0.0, 0.25])
def test_a_collision_penalty_that_is_not_negative_is_refused(penalty):
    with pytest.raises(ValueError, match="collision_penalty"):
        step_ratios([episode(1, 1, 1.0, 1.0)], penalty)


def test_no_episodes_is_refused():
    with pytest.raises(ValueError, match="at least one episode"):
        step_ratios([], -0.25)

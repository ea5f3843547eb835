import math

import numpy as np
import pytest

from herd.world.config import RewardConfig
from herd.world.rewards import TERMS, progress_reward, step_terms


def test_sum_progress_is_alpha_times_total():
    cfg = RewardConfig(progress="sum")
    assert progress_reward(np.array([0.5, -0.1, 0.0]), cfg) == pytest.approx(0.2 * 0.4)


def test_max_progress_keeps_sign_of_largest_magnitude_first_on_ties():
    cfg = RewardConfig(progress="max")
    assert progress_reward(np.array([0.3, -0.7, 0.2]), cfg) == pytest.approx(-0.14)
    assert progress_reward(np.array([0.5, -0.5]), cfg) == pytest.approx(0.1)
    assert progress_reward(np.array([]), cfg) == 0.0


def test_step_distance_penalty_is_alpha_over_beta_per_metre():
    on = RewardConfig(progress="max", step_distance_penalty=True)
    off = RewardConfig()
    assert step_terms(np.zeros(2), 0, 4.0, 1.0, False, on)["step_distance"] == pytest.approx(-0.025 * 4.0)
    assert step_terms(np.zeros(2), 0, 4.0, 1.0, False, off)["step_distance"] == 0.0


def test_delivery_collision_and_non_movement_terms():
    cfg = RewardConfig()
    t = step_terms(np.zeros(1), 2, 1.0, 0.0, True, cfg)
    assert t["delivery"] == 2.0 and t["collision"] == -0.25 and t["non_movement"] == 0.0
    still = step_terms(np.zeros(1), 0, 0.01, math.radians(0.01), False, cfg)
    assert still["non_movement"] == -0.25
    turned = step_terms(np.zeros(1), 0, 0.01, math.radians(1.0), False, cfg)
    assert turned["non_movement"] == 0.0
    assert set(t) == set(TERMS)


def test_bad_progress_mode_is_rejected():
    with pytest.raises(ValueError, match="progress"):
        RewardConfig(progress="mean")
    with pytest.raises(ValueError, match="reward.distance"):
        RewardConfig(distance="metres")


def test_charged_distance_and_terminal_terms():
    cfg = RewardConfig(progress="max", step_distance_penalty=True, terminal=10.0)
    t = step_terms(np.zeros(1), 1, 2.0, 0.0, False, cfg, charged_distance=3.0, all_delivered=True)
    assert t["step_distance"] == pytest.approx(-0.025 * 3.0) and t["terminal"] == 10.0
    assert step_terms(np.zeros(1), 1, 2.0, 0.0, False, cfg)["terminal"] == 0.0

"""Interpolation to the 32-point horizon (reference interpolate_trajectory) and the drop rule."""

from __future__ import annotations

import numpy as np
import pytest
from data_fakes import random_drive

from herd.data.interpolation import HORIZON, arc_length, interpolate_path
from herd.data.recording import Drive
from herd.data.schema import Demonstration


@pytest.mark.parametrize("n", [2, 3, 7, 17, 31, 32])
def test_originals_are_kept_exactly_in_order(n):
    rng = np.random.default_rng(n)
    points = np.cumsum(rng.normal(size=(n, 2)), axis=0)
    path, mask = interpolate_path(points)
    assert path.shape == (HORIZON, 2) and mask.shape == (HORIZON,) and mask.sum() == n
    assert np.array_equal(path[mask], points)  # bit-exact, same order
    assert mask[0] and mask[-1] and np.array_equal(path[-1], points[-1])


@pytest.mark.parametrize("n", [3, 9, 20])
def test_inserted_points_sit_at_even_fractions_of_the_arc_length(n):
    rng = np.random.default_rng(10 + n)
    points = np.cumsum(rng.uniform(0.1, 0.5, size=(n, 2)) * rng.choice([-1, 1], size=(n, 2)), axis=0)
    path, mask = interpolate_path(points)
    total = arc_length(points)[-1]
    s = arc_length(path) / total  # the output walks the same polyline, so its arc length is the input's
    np.testing.assert_allclose(s[-1], 1.0, atol=1e-12)
    np.testing.assert_allclose(s[~mask], np.linspace(0, 1, HORIZON - n + 2)[1:-1], atol=1e-9)
    assert np.all(np.diff(s) >= -1e-12)  # ordered by arc length


def test_a_straight_two_point_drive_becomes_evenly_spaced():
    path, mask = interpolate_path(np.array([[0.0, 0.0], [3.1, 0.0]]))
    np.testing.assert_allclose(path[:, 0], 0.1 * np.arange(32), atol=1e-12)
    assert mask.nonzero()[0].tolist() == [0, 31]


def test_a_drive_that_never_moved_keeps_its_goal_last():
    path, mask = interpolate_path(np.zeros((4, 2)))
    assert mask.sum() == 4 and mask[0] and mask[-1] and not path.any()


@pytest.mark.parametrize("bad", [np.zeros((33, 2)), np.zeros((0, 2)), np.zeros((5, 3)), np.full((4, 2), np.nan)])
def test_bad_input_is_refused(bad):
    with pytest.raises(ValueError):
        interpolate_path(bad)


@pytest.mark.parametrize(("n", "kept"), [(1, False), (2, False), (3, True), (32, True), (33, False), (40, False)])
def test_drop_rule_keeps_3_to_32_recorded_points(n, kept):
    drive = random_drive(np.random.default_rng(n), n=n)
    assert drive.keep() is kept
    if kept:
        assert Demonstration.from_drive(drive, world_seed=0, drive_index=0, layout="large_empty").num_points == n
    else:
        with pytest.raises(ValueError, match="dropped"):
            Demonstration.from_drive(drive, world_seed=0, drive_index=0, layout="large_empty")


def test_records_land_on_the_original_points_and_the_last_fills_the_rest():
    rng = np.random.default_rng(3)
    drive = random_drive(rng, n=5, overhead=True)
    demo = Demonstration.from_drive(drive, world_seed=7, drive_index=2, layout="large_empty")
    assert np.array_equal(demo.positions, drive.positions)
    assert np.array_equal(demo.state[demo.mask], drive.states)
    assert np.array_equal(demo.overhead[demo.mask], drive.overhead)
    assert np.array_equal(demo.state[~demo.mask], np.repeat(drive.states[-1:], 27, axis=0))
    assert np.array_equal(demo.goal, drive.goal)


def test_drive_checks_its_shapes():
    with pytest.raises(ValueError, match="24"):
        Drive(np.zeros((3, 2)), np.zeros((3, 10)), np.zeros(2))

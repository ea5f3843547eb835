"""IQM and its stratified-bootstrap interval against hand-computed values and a seeded coverage check."""

import numpy as np
import pytest

from herd.evaluation.interval import iqm, stratified_bootstrap


@pytest.mark.parametrize(
    ("values", "expected"),
    [
        ([1, 2, 3, 4, 5, 6, 7, 8], 4.5),  # 2 cut each side: mean of 3, 4, 5, 6
        ([100, 0, 3, 100, 1, 0, 2, 100], 26.5),  # unsorted: the middle four 1, 2, 3, 100
        ([10, 1, 2, 3], 2.5),  # 1 cut each side
        ([1, 2, 3, 4, 5, 60], 3.5),  # int(1.5) = 1 cut each side, as scipy's trim_mean
        ([4.0, 6.0], 5.0),  # too few to cut: the mean
        ([[1, 2], [3, 4]], 2.5),  # any shape, flattened
    ],
)
def test_iqm_of_known_arrays(values, expected):
    assert iqm(values) == pytest.approx(expected)


def test_one_outlying_run_moves_the_iqm_less_than_the_mean():
    scores = [0.8, 0.82, 0.79, 0.81, 0.8, 0.83, 0.78, 0.0]
    assert abs(iqm(scores) - 0.8) < 0.01 < abs(np.mean(scores) - 0.8)


def test_the_interval_is_the_point_with_one_run_per_stratum():
    got = stratified_bootstrap([[1.0], [3.0], [2.0], [10.0]], reps=50, seed=0)  # nothing to resample
    assert (got.estimate, got.low, got.high, got.runs) == (2.5, 2.5, 2.5, 4)


def test_the_bootstrap_is_deterministic_for_a_seed():
    strata = [[0.1, 0.5, 0.9], [0.2, 0.4], [0.3, 0.7, 0.8, 0.6]]
    first, again = stratified_bootstrap(strata, seed=3), stratified_bootstrap(strata, seed=3)
    assert first == again
    few = [stratified_bootstrap(strata, reps=25, seed=s) for s in range(5)]  # few replicates: seeds show
    assert len({(g.low, g.high) for g in few}) > 1
    assert first.low < first.estimate < first.high and first.runs == 9
    assert first.text() == f"{first.estimate:.2f} [{first.low:.2f}, {first.high:.2f}]"


def test_resampling_stays_inside_each_stratum():
    # two tasks on different scales: every replicate keeps 3 runs of each, so its IQM averages two of each
    # (49 to 51); an unstratified bootstrap would also draw six runs of one task (an IQM near 1 or 99)
    got = stratified_bootstrap([[0.0, 1.0, 2.0], [98.0, 99.0, 100.0]], reps=4000, seed=0)
    assert got.low >= 49.0 and got.high <= 51.0


def test_the_interval_covers_the_true_iqm_in_a_seeded_check():
    rng = np.random.default_rng(0)
    means = np.array([0.0, 1.0, 2.0, 3.0])  # four tasks, ten runs each, unit normal scores
    population = (means[:, None] + rng.standard_normal((4, 250_000))).reshape(-1)
    truth = iqm(population)
    covered = []
    for trial in range(100):
        runs = means[:, None] + rng.standard_normal((4, 10))
        got = stratified_bootstrap(runs.tolist(), reps=1000, seed=trial)
        covered.append(got.low <= truth <= got.high)
    assert covered[0]  # the first seeded draw
    assert 0.85 <= np.mean(covered) <= 1.0  # nominal 95%: a percentile bootstrap of 40 runs undercovers a little


@pytest.mark.parametrize(
    ("args", "kwargs", "message"),
    [
        ([[]], {}, "needs at least one stratum"),
        ([[[1.0], []]], {}, "stratum 1 is empty"),
        ([[[1.0, float("nan")]]], {}, "stratum 0 holds a non-finite score"),
        ([[[1.0]]], {"reps": 0}, "reps must be a positive integer"),
        ([[[1.0]]], {"confidence": 1.0}, "confidence must be inside"),
    ],
)
def test_bad_input_is_one_clear_error(args, kwargs, message):
    with pytest.raises(ValueError, match=message):
        stratified_bootstrap(*args, **kwargs)


def test_iqm_of_nothing_is_refused():
    with pytest.raises(ValueError, match="empty"):
        iqm([])

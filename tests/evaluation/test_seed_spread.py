"""herd.evaluation.seed_spread: mean ± standard error over training seeds, one seed shown as its mean alone."""

import math

import pytest

from herd.evaluation.seed_spread import mean_se, plus_minus


def test_the_error_is_the_standard_error_over_seeds():
    mean, se = mean_se([1.0, 2.0, 3.0])
    assert mean == 2.0 and se == pytest.approx(1.0 / math.sqrt(3))
    assert plus_minus(mean, se, 2) == "2.00 ± 0.58"
    assert plus_minus(-mean, se, 0, "+") == "-2 ± 1"


def test_one_seed_has_no_spread():
    mean, se = mean_se(iter([4.25]))
    assert mean == 4.25 and math.isnan(se)
    assert plus_minus(mean, se, 1, "+") == "+4.2"


def test_no_seed_is_refused():
    with pytest.raises(ValueError, match="at least one value"):
        mean_se([])

"""A row's value over its training seeds and the standard error over them, as the experiment tables print it.

Issue 20's rule: a difference inside the training seeds' spread is not a finding, so every analysis of the
shipped tables reports mean ± standard error over training seeds, and one seed shows its mean alone.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable


def mean_se(values: Iterable[float]) -> tuple[float, float]:
    """Mean of one value per training seed and its standard error (nan with one seed)."""
    xs = list(values)
    if not xs:
        raise ValueError("mean_se needs at least one value")
    return statistics.mean(xs), statistics.stdev(xs) / math.sqrt(len(xs)) if len(xs) > 1 else math.nan


def plus_minus(mean: float, se: float, digits: int, sign: str = "") -> str:
    """ "mean ± se" at `digits` decimals (`sign="+"` signs the mean); the mean alone when se is nan."""
    return f"{mean:{sign}.{digits}f}" + ("" if math.isnan(se) else f" ± {se:.{digits}f}")

"""Interquartile mean with stratified-bootstrap confidence intervals, as rliable reports few-seed results.

Agarwal et al. (NeurIPS 2021, "Deep RL at the edge of the statistical precipice"): with a handful of
training runs per task, the mean ± standard error of each task says little; the interquartile mean
(IQM: the mean of the middle 50% of all runs' scores over all tasks) is robust to one outlying run, and a
stratified bootstrap (runs resampled with replacement within each task) gives its interval. numpy only:
rliable itself installs arch, scipy, pandas, seaborn and absl-py for what is here a few lines of numpy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Interval:
    """A point estimate, its confidence interval and how many scores (runs x tasks) it pools."""

    estimate: float
    low: float
    high: float
    runs: int
    confidence: float

    def text(self, digits: int = 2) -> str:
        """ "0.85 [0.80, 0.90]": the estimate and its interval."""
        return f"{self.estimate:.{digits}f} [{self.low:.{digits}f}, {self.high:.{digits}f}]"


def _trimmed_mean(sorted_scores: np.ndarray) -> np.ndarray:
    """The IQM along the last axis of scores already sorted along it: a quarter cut from each end (rounded
    down, as scipy.stats.trim_mean(x, 0.25) cuts), the rest averaged."""
    n = sorted_scores.shape[-1]
    cut = int(0.25 * n)
    return sorted_scores[..., cut : n - cut].mean(axis=-1)


def _scores(values: Sequence[float] | np.ndarray, what: str) -> np.ndarray:
    scores = np.asarray(values, dtype=np.float64).reshape(-1)
    if scores.size == 0:
        raise ValueError(f"{what} is empty: the interquartile mean needs at least one score")
    if not np.isfinite(scores).all():
        raise ValueError(f"{what} holds a non-finite score: {scores.tolist()}")
    return scores


def iqm(values: Sequence[float] | np.ndarray) -> float:
    """Interquartile mean of every score given (any shape, flattened)."""
    return float(_trimmed_mean(np.sort(_scores(values, "the scores"))))


def stratified_bootstrap(
    strata: Sequence[Sequence[float]], reps: int = 2000, confidence: float = 0.95, seed: int = 0
) -> Interval:
    """IQM over all the strata's scores (one stratum per task, one score per training run) and its
    percentile interval: each of `reps` replicates draws every stratum's runs again with replacement, so
    each task keeps its count of runs; deterministic for a `seed`."""
    if not strata:
        raise ValueError("stratified_bootstrap needs at least one stratum (task)")
    if not (isinstance(reps, int) and reps >= 1):
        raise ValueError(f"reps must be a positive integer, got {reps!r}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be inside (0, 1), got {confidence!r}")
    groups = [_scores(s, f"stratum {k}") for k, s in enumerate(strata)]
    rng = np.random.default_rng(seed)
    drawn = [g[rng.integers(0, len(g), size=(reps, len(g)))] for g in groups]  # [reps, runs of the task]
    replicates = _trimmed_mean(np.sort(np.concatenate(drawn, axis=1), axis=1))
    tail = 100.0 * (1.0 - confidence) / 2.0
    low, high = np.percentile(replicates, [tail, 100.0 - tail])
    total = sum(len(g) for g in groups)
    return Interval(iqm(np.concatenate(groups)), float(low), float(high), total, confidence)

"""Percentile bootstrap confidence intervals of a nearest-rank quantile, without resampling.

The design-relevant score at percentile P of N customers is the order
statistic ``x_(r)``, ``r = ceil(P/100 N)`` (nearest rank, as
:func:`fleet.services.ranking.nearest_rank`). Its bootstrap replicate (the
same statistic of N customers drawn with replacement) is ``x_(M)``, and the
distribution of M is known exactly: the r-th smallest of a resample is at
most ``x_(m)`` when at least r of the N draws fall among the m smallest,

    P(M <= m) = P(Binomial(N, m/N) >= r).

:func:`bootstrap_ordinals` draws B replicates from this distribution by
inversion: B uniforms and one vectorised binomial tail over the m within
40 standard deviations sqrt(N p (1 - p)) plus 64 of r (outside, the tail is
0 or 1 in double precision). The replicates have the distribution of
ordinary resampling, at O(sqrt(N) + B log N) instead of O(B N).
:func:`resample_ordinals` is that ordinary resampling (in blocks of
resamples), kept as the reference the tests and the benchmark compare with.

:func:`quantile_interval` is the percentile bootstrap interval from the B
replicates: their alpha/2 and 1 - alpha/2 empirical quantiles (inverted
empirical CDF: replicate values, no interpolation). For a high quantile it
undercovers slightly at small N, by the discreteness of order statistics:
for P95 its exact coverage (B -> infinity, from the binomial) is 0.932 at
N = 500, 0.947 at N = 2,000 and 0.950 at N = 20,000; populations have 10^5
customers.

Pure functions over numpy arrays; imports numpy, ``scipy.stats`` and
:func:`fleet.services.ranking.nearest_rank`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.stats import binom

from fleet.services.ranking import nearest_rank

_WINDOW_SD = 40.0
_WINDOW_MIN = 64  # at the extremes (P near 0 or 100) the tails are geometric: e^-64 << 2^-53

__all__ = [
    "QuantileEstimate",
    "bootstrap_ordinals",
    "quantile_interval",
    "resample_ordinals",
]


@dataclass(frozen=True)
class QuantileEstimate:
    """Nearest-rank quantile ``value`` (1-based ascending ``ordinal``) of the data, and
    its percentile bootstrap interval ``ci_low .. ci_high`` at ``confidence`` from
    ``replicates`` replicates (both None when ``replicates`` is 0)."""

    percentile: float
    ordinal: int
    value: float
    ci_low: float | None
    ci_high: float | None
    confidence: float
    replicates: int


def bootstrap_ordinals(n: int, ordinal: int, replicates: int,
                       rng: np.random.Generator) -> np.ndarray:
    """1-based ordinals M of ``replicates`` bootstrap replicates of the ``ordinal``-th
    smallest of n values (exact resampling distribution, see the module docstring)."""
    # M lies within a few sd = sqrt(n p (1 - p)) of the ordinal; beyond _WINDOW_SD sd the
    # CDF is 0 or 1 to far below double precision (Chernoff), so only the window is computed
    p = ordinal / n
    half = math.ceil(_WINDOW_SD * math.sqrt(n * p * (1.0 - p))) + _WINDOW_MIN
    lo, hi = max(1, ordinal - half), min(n, ordinal + half)
    m = np.arange(lo, hi + 1)
    cdf = binom.sf(ordinal - 1, n, m / n)
    cdf[-1] = 1.0  # P(M <= hi) = 1 up to rounding; guards the search
    u = rng.random(replicates)
    return np.searchsorted(cdf, u, side="left") + lo


def resample_ordinals(values_sorted: np.ndarray, ordinal: int, replicates: int,
                      rng: np.random.Generator, block: int = 32) -> np.ndarray:
    """The same replicates by ordinary resampling: draw n indices with replacement,
    take the ``ordinal``-th smallest; ``block`` resamples at a time. Returns 1-based
    ordinals into ``values_sorted`` (ascending), so ties do not matter."""
    n = values_sorted.size
    out = np.empty(replicates, dtype=np.int64)
    for start in range(0, replicates, block):
        b = min(block, replicates - start)
        idx = rng.integers(0, n, size=(b, n))
        out[start:start + b] = np.partition(idx, ordinal - 1, axis=1)[:, ordinal - 1] + 1
    return out


def _inverted_cdf(q: float, b: int) -> int:
    """0-based index of the smallest of b sorted replicates whose empirical CDF is >= q."""
    return min(b - 1, max(0, math.ceil(q * b - 1e-9) - 1))


def quantile_interval(values: np.ndarray, percentile: float, *, replicates: int,
                      confidence: float, rng: np.random.Generator,
                      presorted: bool = False) -> QuantileEstimate:
    """The nearest-rank ``percentile`` of ``values`` and its bootstrap interval."""
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    x = np.asarray(values, dtype=float)
    x = x if presorted else np.sort(x)
    n = x.size
    r = nearest_rank(percentile, n)
    if replicates <= 0:
        return QuantileEstimate(percentile, r, float(x[r - 1]), None, None, confidence, 0)
    reps = np.sort(x[bootstrap_ordinals(n, r, replicates, rng) - 1])
    alpha = 1.0 - confidence
    lo = reps[_inverted_cdf(alpha / 2, replicates)]
    hi = reps[_inverted_cdf(1.0 - alpha / 2, replicates)]
    return QuantileEstimate(percentile, r, float(x[r - 1]), float(lo), float(hi), confidence,
                            replicates)

"""Readable per-customer specification of :mod:`fleet.population.sampling`, in plain Python.

One customer at a time, loops and :func:`math.erf` only: the histograms
``n_ij`` of customer k from its draws (yearly distance, class shares, pace,
curve share) and its damage scores with each matrix (Eq. 4.2 / 5.6, null
cells counted as uncovered seconds). The tests prove the vectorised
sampler equal to this; ``bench/population.py`` times it as the naive
baseline. It is slow (about a millisecond per customer) and not used
otherwise.

Test support, not shipped in the wheel (it was
``fleet.population._reference``). Imports the standard library,
:mod:`onboard` and (for types) :mod:`fleet.population`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from fleet.population.sampling import Population
from onboard.damage_matrix import DamageMatrix
from onboard.histograms import LATERAL_AXIS_G_MPS2, LATERAL_ROWS_1PM, SPEED_BINS_MPS

__all__ = ["customer_histograms", "customer_scores"]

_EDGES = [2.5 + 5.0 * k for k in range(13)]


def _bin_of(v_mps: float) -> int:
    """Nearest speed-bin centre (ties up), at least bin 0, at most bin 11."""
    return min(11, max(0, math.floor((v_mps - 2.5) / 5.0)))


def _cdf(x: float, mean: float, sd: float) -> float:
    if sd == 0:
        return 1.0 if mean < x else 0.0
    return 0.5 * (1.0 + math.erf((x - mean) / (sd * math.sqrt(2.0))))


def _speed_shares(mean: float, sd: float, cap: float) -> list[float]:
    cap_bin = 11 if math.isinf(cap) else _bin_of(cap)
    q = []
    for j in range(12):
        if j < cap_bin:
            q.append(_cdf(_EDGES[j + 1], mean, sd) - _cdf(_EDGES[j], mean, sd))
        elif j == cap_bin:
            q.append(1.0 - _cdf(_EDGES[j], mean, sd))
        else:
            q.append(0.0)
    moving = sum(q)
    return [x / moving for x in q] if moving > 0 else [1.0] + [0.0] * 11


def _row_shares(median: float, sigma: float) -> list[float]:
    rows = LATERAL_ROWS_1PM
    out = []
    for i in range(12):
        hi = math.inf if i == 0 else math.sqrt(rows[i - 1] * rows[i])
        lo = 0.0 if i == 11 else math.sqrt(rows[i] * rows[i + 1])
        if sigma == 0:
            out.append(1.0 if lo <= median < hi else 0.0)  # a tie goes to the larger c
        else:
            def f(c: float) -> float:
                if c == 0.0:
                    return 0.0
                if math.isinf(c):
                    return 1.0
                return 0.5 * (1.0 + math.erf(math.log(c / median) / (sigma * math.sqrt(2.0))))
            out.append(f(hi) - f(lo))
    return out


def customer_histograms(population: Population, k: int) -> tuple[list[list[float]],
                                                                 list[list[float]]]:
    """Vertical (8 x 12) and lateral (12 x 12) histograms in seconds of customer ``k``."""
    p = population.personas.personas[int(population.persona_index[k])]
    km, pace = float(population.distance_km[k]), float(population.pace[k])
    vertical = [[0.0] * 12 for _ in range(8)]
    for i in range(8):
        share = float(population.class_share[k, i])
        if share == 0:
            continue
        q = _speed_shares(pace * p.speed_mean_mps[i], pace * p.speed_sd_mps[i],
                          p.max_speed_mps[i])
        mean_speed = sum(qj * v for qj, v in zip(q, SPEED_BINS_MPS, strict=True))
        t_class = km * 1000.0 * share / mean_speed
        vertical[i] = [t_class * qj for qj in q]
    total = sum(map(sum, vertical))
    overall = [sum(vertical[i][j] for i in range(8)) / total for j in range(12)]
    t_curve = float(population.curve_share[k]) * total
    rows = _row_shares(p.median_curvature_1pm, p.curvature_sigma)
    lateral = [[0.0] * 12 for _ in range(12)]
    for i in range(12):
        cap = math.sqrt(p.lateral_g * LATERAL_AXIS_G_MPS2 / LATERAL_ROWS_1PM[i])
        cap_bin = _bin_of(cap)
        for j in range(12):
            if j < cap_bin:
                lateral[i][j] = t_curve * rows[i] * overall[j]
            elif j == cap_bin:
                lateral[i][j] = t_curve * rows[i] * sum(overall[cap_bin:])
    return vertical, lateral


def customer_scores(population: Population, k: int,
                    matrices: Sequence[DamageMatrix]) -> list[tuple[float, float]]:
    """(damage score, uncovered seconds) of customer ``k`` for each matrix."""
    vertical, lateral = customer_histograms(population, k)
    out = []
    for m in matrices:
        n = vertical if m.kind == "vertical" else lateral
        score = uncovered = 0.0
        for i, row in enumerate(m.values):
            for j, d in enumerate(row):
                if d is None:
                    uncovered += n[i][j]
                else:
                    score += n[i][j] * d
        out.append((score, uncovered))
    return out

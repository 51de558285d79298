"""Damage scores of a synthetic population: Eq. 4.2 / 5.6 per customer and load, in chunks.

For every customer k and damage matrix, ``d_tot(k) = sum_ij n_ij(k) d_ij``
over the matrix's service cells (the maths of
:func:`onboard.damage_matrix.damage_scores` and of the fleet ranking, as
one matrix product per kind for all loads at once), on the expected
histograms of :func:`fleet.population.sampling.expected_histograms`;
vertical matrices score the vertical histogram, lateral ones the lateral
histogram.
Seconds in null cells are ``uncovered_s`` (no damage score there), never
silent zero damage. Customers are scored ``chunk_size`` at a time so that
memory stays at a few tens of MB for any N.

Imports numpy, :mod:`onboard.damage_matrix` and :mod:`fleet.population`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from fleet.population.sampling import Population, expected_histograms
from onboard.damage_matrix import KINDS, DamageMatrix

__all__ = ["PopulationScores", "score_population", "top_persona_shares"]

CHUNK_SIZE = 4096


@dataclass(frozen=True)
class PopulationScores:
    """Per customer (rows) and load (columns, in ``loads`` order): ``damage_score``
    per year (the matrices' unit times seconds), ``uncovered_s`` and ``counted_s``
    seconds per year in null and in service cells; ``distance_km`` per year."""

    loads: tuple[str, ...]
    kinds: tuple[str, ...]
    damage_score: np.ndarray
    uncovered_s: np.ndarray
    counted_s: np.ndarray
    distance_km: np.ndarray

    def per_1000_km(self) -> np.ndarray:
        """``damage_score`` divided by the yearly distance in 1,000 km (0 without distance)."""
        km = self.distance_km[:, None] / 1000.0
        return np.divide(self.damage_score, km, out=np.zeros_like(self.damage_score),
                         where=km > 0)


def _weights(matrices: Sequence[DamageMatrix]) -> np.ndarray:
    """(cells, 3 L): per matrix the damage score per second, 1 in null cells, 1 in
    service cells; a histogram row times this gives score, uncovered s and counted s."""
    w = []
    for m in matrices:
        d = m.values_array().ravel()
        w += [np.nan_to_num(d, nan=0.0), np.isnan(d).astype(float), np.isfinite(d).astype(float)]
    return np.stack(w, axis=1)


def score_population(population: Population, matrices: Sequence[DamageMatrix], *,
                     chunk_size: int = CHUNK_SIZE,
                     progress: Callable[[float], None] | None = None) -> PopulationScores:
    """Scores of every customer for every matrix; ``progress(fraction)`` after each chunk.

    Per chunk one matrix product per kind: the (n, cells) histograms times the stacked
    weights of every matrix of that kind (:func:`_weights`); equal to
    :func:`onboard.damage_matrix.damage_scores` matrix by matrix (the tests check it).
    """
    n, m = population.n_customers, len(matrices)
    out = np.zeros((n, 3 * m))
    kinds = {k: [j for j, x in enumerate(matrices) if x.kind == k] for k in KINDS}
    weights = {k: _weights([matrices[j] for j in js]) for k, js in kinds.items() if js}
    cols = {k: np.ravel([[3 * j, 3 * j + 1, 3 * j + 2] for j in js]) for k, js in kinds.items()}
    for start in range(0, n, chunk_size):
        stop = min(start + chunk_size, n)
        vertical, lateral = expected_histograms(population, start, stop)
        for kind, counts in (("vertical", vertical), ("lateral", lateral)):
            if kind in weights:
                out[start:stop, cols[kind]] = counts.reshape(stop - start, -1) @ weights[kind]
        if progress is not None:
            progress(stop / n)
    return PopulationScores(tuple(x.load for x in matrices), tuple(x.kind for x in matrices),
                            out[:, 0::3], out[:, 1::3], out[:, 2::3], population.distance_km)


def top_persona_shares(score: np.ndarray, persona_index: np.ndarray, n_personas: int,
                       top_percent: float,
                       order: np.ndarray | None = None) -> tuple[int, np.ndarray]:
    """How many customers are in the top ``top_percent`` % by score (at least one) and
    each persona's share among them. ``order`` is ``np.argsort(score, kind="stable")``
    if the caller has it; among equal scores the later customer counts as the higher."""
    if not 0.0 < top_percent <= 100.0:
        raise ValueError(f"top_percent must be in (0, 100], got {top_percent}")
    k = max(1, min(score.size, math.ceil(top_percent / 100.0 * score.size - 1e-9)))
    ascending = np.argsort(score, kind="stable") if order is None else order
    return k, np.bincount(persona_index[ascending[-k:]], minlength=n_personas) / k

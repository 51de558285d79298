"""Monte Carlo customer population: per-customer draws and their expected histograms n_ij.

:func:`draw_population` draws, with one seed, how many customers each
persona has (multinomial over the shares) and for every customer k its
yearly distance D_k (lognormal), class shares s_ik (Dirichlet), pace factor
f_k (lognormal, multiplies every speed) and share of time in curves
(Beta), as in :mod:`fleet.population.personas`. That is all the randomness:
a customer's histograms follow from these by :func:`expected_histograms`,
in seconds per cell (expected counts; a year has ~10^5 s of riding, so the
counting noise of whole seconds is far below the scatter modelled here).

Vertical histogram (rows A..H x the 12 speed bins, thesis Table 4.2): on
class i the per-second mean speed is ``f_k * Normal(mean_i, sd_i)``, clipped
at the rider's v(r) (a faster second is ridden at the cap) and binned to the
nearest centre; seconds below 2.5 m/s are standstill and not counted
(:func:`speed_bin_probabilities` gives the time shares q_ij). The class
time follows from the distance: ``T_i = D_k s_ik / sum_j q_ij v_j``, so
the cells' distances at their bin-centre speeds add up to D_k exactly, and
``n_ij = T_i q_ij``.

Lateral histogram (curvature rows c_i = g / v_i^2 x speed bins, Table 5.2):
the curve seconds ``T_curve = share_k * sum_i T_i`` are spread over the
curvature rows by a lognormal curvature (:func:`curvature_row_probabilities`,
binned like :func:`onboard.histograms.lateral_row_index`). In row i the
customer rides its overall speed distribution clipped at the curve speed
``v = sqrt(g_th g / c_i)`` (thesis Eq. 4.12, g = 9.81 m/s^2 as on the axis),
never below the lowest bin. With ``g_th <= 1`` every second lands in a
valid cell (``v^2 c <= 1 g``). The vertical histogram is not corrected for
the slower curve seconds: it is the speed distribution per class as given.

Pure numpy/scipy functions; imports numpy, ``scipy.special``,
:mod:`onboard.histograms` and :mod:`fleet.population.personas`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr

from fleet.population.personas import Persona, PersonaSet
from onboard.histograms import (
    LATERAL_AXIS_G_MPS2,
    LATERAL_ROWS_1PM,
    ROAD_CLASSES,
    SPEED_BINS_MPS,
    STANDSTILL_MPS,
    lateral_row_index,
    speed_bin_index,
)

__all__ = [
    "SPEED_EDGES_MPS",
    "Population",
    "curvature_row_probabilities",
    "curve_speed_bins",
    "draw_population",
    "expected_histograms",
    "speed_bin_probabilities",
]

_V = np.asarray(SPEED_BINS_MPS)
_NJ = _V.size
_NI = len(ROAD_CLASSES)
SPEED_EDGES_MPS = np.concatenate([[STANDSTILL_MPS], _V + 2.5])
"""The 13 speed-bin edges in m/s: 2.5, 7.5, ..., 62.5."""
_ROWS = np.asarray(LATERAL_ROWS_1PM)
_LN_BOUNDS_ASC = np.log(np.sqrt(_ROWS[:-1] * _ROWS[1:]))[::-1]


def speed_bin_probabilities(mean_mps: np.ndarray | float, sd_mps: np.ndarray | float,
                            cap_mps: np.ndarray | float = np.inf) -> np.ndarray:
    """Share of the moving time in each speed bin (centres 5..60 m/s), shape ``(..., 12)``.

    The per-second mean speed is Normal(``mean_mps``, ``sd_mps``) in m/s
    (``sd_mps = 0``: always ``mean_mps``), clipped at ``cap_mps`` (m/s;
    ``inf`` = no cap), binned to the nearest centre (above 62.5 m/s: the
    last bin). Standstill (below 2.5 m/s) is not counted: the shares are
    renormalised to the moving time, and a speed that is never moving gives
    the lowest bin. Arguments broadcast.
    """
    mean, sd, cap = (np.asarray(x, dtype=float) for x in
                     np.broadcast_arrays(mean_mps, sd_mps, cap_mps))
    cap_bin = np.where(np.isinf(cap), _NJ - 1, np.maximum(speed_bin_index(cap), 0))
    spread = sd > 0
    z = (SPEED_EDGES_MPS - mean[..., None]) / np.where(spread, sd, 1.0)[..., None]
    below = ndtr(z)  # P(v < edge)
    if not spread.all():
        below = np.where(spread[..., None], below, mean[..., None] < SPEED_EDGES_MPS)
    # every second faster than the cap bin's lower edge is ridden in the cap bin (above
    # 62.5 m/s: the last bin): P(v < edge) = 1 for the edges above it
    below = np.where(np.arange(_NJ + 1) > cap_bin[..., None], 1.0, below)
    p = np.diff(below, axis=-1)
    moving = 1.0 - below[..., :1]
    lowest = (np.arange(_NJ) == 0).astype(float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(moving > 0, p / moving, lowest)


def curvature_row_probabilities(median_curvature_1pm: float, sigma: float) -> np.ndarray:
    """Share of the curve time in each lateral row (0 = 0.3924 1/m), shape ``(12,)``.

    Curvature lognormal with median ``median_curvature_1pm`` (1/m) and
    ``sigma`` the sd of its logarithm (0: one curvature), binned as
    :func:`onboard.histograms.lateral_row_index` bins (nearest row in log
    space, clipped to the axis).
    """
    if sigma == 0:
        out = np.zeros(_NJ)
        out[int(lateral_row_index(median_curvature_1pm))] = 1.0
        return out
    below = ndtr((_LN_BOUNDS_ASC - np.log(median_curvature_1pm)) / sigma)
    ascending = np.diff(np.concatenate([[0.0], below, [1.0]]))
    return np.asarray(ascending[::-1])


def curve_speed_bins(lateral_g: float) -> np.ndarray:
    """Speed-bin index of the curve speed ``sqrt(g_th g / c_i)`` of each lateral row (Eq. 4.12).

    ``lateral_g`` is g_th in g; g = 9.81 m/s^2 (the axis's g), so with
    ``lateral_g = 1`` row i's cap is exactly speed bin i. Never below bin 0.
    """
    cap_mps = np.sqrt(lateral_g * LATERAL_AXIS_G_MPS2 / _ROWS)
    return np.maximum(speed_bin_index(cap_mps), 0)


@dataclass(frozen=True)
class Population:
    """Every synthetic customer's draws; customers are in persona blocks, file order.

    ``persona_index`` (N,) indexes ``personas.personas``; ``distance_km``
    (N,) yearly distance in km; ``class_share`` (N, 8) share of the distance
    per class A..H; ``pace`` (N,) speed factor; ``curve_share`` (N,) share of
    the riding time in curves. ``seed`` is the seed they were drawn with.
    """

    personas: PersonaSet
    persona_index: np.ndarray
    distance_km: np.ndarray
    class_share: np.ndarray
    pace: np.ndarray
    curve_share: np.ndarray
    seed: int

    @property
    def n_customers(self) -> int:
        return int(self.persona_index.size)

    def persona_counts(self) -> np.ndarray:
        """Customers per persona, in file order."""
        return np.bincount(self.persona_index, minlength=len(self.personas.personas))


def _lognormal(rng: np.random.Generator, median: float, sigma: float, n: int) -> np.ndarray:
    if sigma == 0:
        return np.full(n, median)
    return np.asarray(median * np.exp(sigma * rng.standard_normal(n)))


def _class_shares(rng: np.random.Generator, p: Persona, n: int) -> np.ndarray:
    mean = np.asarray(p.class_share)
    if p.class_concentration is None:
        return np.tile(mean, (n, 1))
    out = np.zeros((n, _NI))
    pos = np.flatnonzero(mean > 0)
    if pos.size == 1:
        out[:, pos[0]] = 1.0
    else:
        out[:, pos] = rng.dirichlet(p.class_concentration * mean[pos], size=n)
    return out


def _curve_shares(rng: np.random.Generator, p: Persona, n: int) -> np.ndarray:
    m = p.curve_time_share
    if p.curve_concentration is None or m in (0.0, 1.0):
        return np.full(n, m)
    k = p.curve_concentration
    return np.asarray(rng.beta(k * m, k * (1.0 - m), size=n))


def draw_population(personas: PersonaSet, n_customers: int, seed: int) -> Population:
    """Draw ``n_customers`` synthetic customers (see the module docstring); reproducible."""
    if n_customers < 1:
        raise ValueError(f"n_customers must be >= 1, got {n_customers}")
    rng = np.random.default_rng(seed)
    shares = np.array([p.share for p in personas.personas])
    counts = rng.multinomial(n_customers, shares / shares.sum())
    parts: dict[str, list[np.ndarray]] = {k: [] for k in ("i", "km", "s", "pace", "curve")}
    for i, (p, n) in enumerate(zip(personas.personas, counts.tolist(), strict=True)):
        parts["i"].append(np.full(n, i, dtype=np.int64))
        parts["km"].append(_lognormal(rng, p.median_km, p.distance_sigma, n))
        parts["s"].append(_class_shares(rng, p, n))
        parts["pace"].append(_lognormal(rng, 1.0, p.pace_sigma, n))
        parts["curve"].append(_curve_shares(rng, p, n))
    cat = {k: np.concatenate(v) for k, v in parts.items()}
    return Population(personas, cat["i"], cat["km"], cat["s"], cat["pace"], cat["curve"], seed)


def _curve_operator(p: Persona) -> np.ndarray:
    """(12, 144): overall speed shares -> curve-time shares per lateral cell (row-major).

    Row i takes the share ``rows[i]`` of the curve time; in it, speed bins below the
    curve-speed bin b_i keep their share and every bin from b_i up is ridden in b_i.
    """
    rows = curvature_row_probabilities(p.median_curvature_1pm, p.curvature_sigma)
    cap_bin = curve_speed_bins(p.lateral_g)
    op = np.zeros((_NJ, _NJ, _NJ))  # from speed bin k, row i, to speed bin j
    for i, b in enumerate(cap_bin.tolist()):
        op[np.arange(b), i, np.arange(b)] = rows[i]
        op[b:, i, b] = rows[i]
    return op.reshape(_NJ, _NJ * _NJ)


def _persona_block(p: Persona, km: np.ndarray, share: np.ndarray, pace: np.ndarray,
                   curve: np.ndarray, vertical: np.ndarray, lateral: np.ndarray) -> None:
    """Expected histograms of n customers of one persona, in s, written into
    ``vertical`` (n, 8, 12) and ``lateral`` (n, 12, 12) (both zero on entry)."""
    # only the classes the persona rides (a share of 0 stays 0 under Dirichlet scatter)
    act = np.flatnonzero(np.asarray(p.class_share) > 0)
    mean, sd = np.asarray(p.speed_mean_mps)[act], np.asarray(p.speed_sd_mps)[act]
    cap = np.asarray(p.max_speed_mps)[act]
    if p.pace_sigma > 0:
        q = speed_bin_probabilities(pace[:, None] * mean, pace[:, None] * sd, cap)
    else:
        q = speed_bin_probabilities(mean, sd, cap)[None]
    t_class_s = km[:, None] * 1000.0 * share[:, act] / (q @ _V)  # T_i = D s_i / sum_j q_ij v_j
    vertical[:, act] = t_class_s[:, :, None] * q
    if p.curve_time_share == 0:
        return
    t_total_s = t_class_s.sum(axis=1)
    if q.shape[0] == 1:
        q_all = t_class_s @ q[0]
    else:
        q_all = np.einsum("na,naj->nj", t_class_s, q)
    q_all /= np.where(t_total_s > 0, t_total_s, 1.0)[:, None]
    out = lateral.reshape(-1, _NJ * _NJ)  # a view: the slice is C-contiguous
    np.multiply(q_all @ _curve_operator(p), (curve * t_total_s)[:, None], out=out)


def expected_histograms(population: Population, start: int = 0,
                        stop: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Vertical (n, 8, 12) and lateral (n, 12, 12) histograms in seconds of customers
    ``start:stop`` (the axes of :mod:`onboard.histograms`); deterministic given the draws."""
    stop = population.n_customers if stop is None else min(stop, population.n_customers)
    n = max(stop - start, 0)
    vertical = np.zeros((n, _NI, _NJ))
    lateral = np.zeros((n, _NJ, _NJ))
    bounds = np.concatenate([[0], np.cumsum(population.persona_counts())])
    for i, p in enumerate(population.personas.personas):
        lo, hi = max(int(bounds[i]), start), min(int(bounds[i + 1]), stop)
        if lo >= hi:
            continue
        sl = slice(lo, hi)
        _persona_block(p, population.distance_km[sl], population.class_share[sl],
                       population.pace[sl], population.curve_share[sl],
                       vertical[lo - start:hi - start], lateral[lo - start:hi - start])
    return vertical, lateral

"""Ranking customers by total damage score and naming the design-relevant one.

For each load, ``d_tot(k) = sum_ij n_ij(k) d_ij`` (thesis Eq. 4.2 with a
vertical matrix, Eq. 5.6 with a lateral one) over the cells where the
newest matrix of the load's chosen statistic (median unless asked
otherwise, :mod:`fleet.services.matrices`) has a value; every ranking says
which statistic and version it used. Seconds a customer spent in null cells
(special and misuse loads, Fig. 4.10, or above 1 g laterally) have no
damage score: they are reported as ``uncovered_seconds``, not counted as
zero damage silently. A longitudinal matrix (braking and acceleration x
speed) scores the longitudinal histogram the same way; the riding seconds of
a customer's logs that have no longitudinal histogram (written before
motoprofile measured it) are uncovered seconds of every longitudinal
ranking. With ``per_1000_km`` the score is divided by the
customer's distance in thousands of km (0 for a customer without distance).

Ranks: 1 is the most damaging; equal scores rank by vehicle_id. A score
that is not a finite number (possible only with data an earlier version
stored without bounds, e.g. a matrix value of 1e308) ranks above every
finite one (an infinite score is the largest; NaN, which has no order,
counts as one too) and is reported as such for that customer, so no customer
can make the ranking fail for all. The
design-relevant customer at percentile P (0 < P <= 100) is found by the
nearest-rank rule: with N customers sorted by ascending score, it is the
one at ordinal ``n = ceil(P / 100 * N)`` (1-based), i.e. rank ``N - n + 1``.
P = 100 gives the most damaging customer, P = 50 the median one (the lower
middle for even N).

Speed: each process keeps a :class:`ScoreCache` of every customer's score
and uncovered seconds per matrix version (load, statistic, version). The
first ranking (and the first with a new matrix version) reads all customers
once and scores them with one sparse matrix product over their stored cells
(:mod:`fleet.cells`); later
rankings read only the customers changed since (``customers.change_seq``,
handed out in commit order, so nothing is missed) and select the ranks
asked for with ``np.partition`` instead of sorting everyone. An erasure
(:mod:`fleet.services.erasure`) takes a change_seq like an upload, so every
worker's cache sees it at its next ranking: a customer left without logs is
dropped, one with fewer logs rescored.

Imports the standard library, numpy, scipy.sparse, :mod:`fleet` modules
below services and :mod:`onboard.damage_matrix`.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from fleet import cells
from fleet.db.engine import Database
from fleet.errors import InvalidDocument
from fleet.repositories import customers as repo
from fleet.services.matrices import DEFAULT_STATISTIC, StoredMatrix, get_matrix, list_matrices
from onboard.damage_matrix import KINDS, DamageMatrix

__all__ = [
    "DesignRelevant",
    "Ranked",
    "Ranking",
    "ScoreCache",
    "loads_of_kind",
    "nearest_rank",
    "rank_customers",
    "score_cells",
    "warm_cache",
]


@dataclass(frozen=True)
class Ranked:
    """One customer in a ranking."""

    vehicle_id: str
    damage_score: float
    rank: int
    uncovered_seconds: int
    distance_m: float


@dataclass(frozen=True)
class DesignRelevant:
    """The customer at the percentile."""

    vehicle_id: str
    damage_score: float
    rank: int


@dataclass(frozen=True)
class Ranking:
    """The ranking of one load: ``customers`` (best first, at most ``limit``),
    ``customer_count`` (all), ``design_relevant`` (None without customers)."""

    load: str
    kind: str
    matrix_version: int
    statistic: str
    percentile: float
    per_1000_km: bool
    customer_count: int
    uncovered_seconds: int
    customers: tuple[Ranked, ...]
    design_relevant: DesignRelevant | None


def nearest_rank(percentile: float, n: int) -> int:
    """1-based ordinal in ascending order of the nearest-rank percentile of n values."""
    if not 0.0 < percentile <= 100.0:
        raise InvalidDocument(f"percentile must be in (0, 100], got {percentile}")
    if n < 1:
        raise InvalidDocument("no customers to take a percentile of")
    # the small tolerance keeps e.g. 0.95 * 20 = 19.000000000000004 at 19
    return max(1, min(n, math.ceil(percentile / 100.0 * n - 1e-9)))


def _weights(matrix: DamageMatrix) -> np.ndarray:
    """(N_CELLS, 2): damage score per second and 1 for a null cell, in cell index space."""
    d = matrix.values_array().ravel()
    offset = cells.offset_of(matrix.kind)
    w = np.zeros((cells.N_CELLS, 2))
    w[offset:offset + d.size, 0] = np.nan_to_num(d, nan=0.0)
    w[offset:offset + d.size, 1] = np.isnan(d)
    if matrix.kind == "longitudinal":  # riding of logs without the histogram: unmeasured
        w[cells.UNMEASURED_LONGITUDINAL_CELL, 1] = 1.0
    return w


def _csr(blobs: Sequence[bytes]) -> sp.csr_matrix:
    """Customers x cells seconds as a sparse matrix, straight from the stored blobs."""
    sizes = np.fromiter((len(b) for b in blobs), dtype=np.int64, count=len(blobs))
    rec = np.frombuffer(b"".join(blobs), dtype=cells.CELL_DTYPE)
    indptr = np.zeros(len(blobs) + 1, dtype=np.int64)
    np.cumsum(sizes // cells.CELL_DTYPE.itemsize, out=indptr[1:])
    return sp.csr_matrix((rec["n"].astype(np.float64), rec["cell"].astype(np.int32), indptr),
                         shape=(len(blobs), cells.N_CELLS))


def score_cells(blobs: Sequence[bytes],
                matrices: Sequence[DamageMatrix]) -> tuple[np.ndarray, np.ndarray]:
    """Damage scores and uncovered seconds, each (customers, matrices), from stored cells.

    One sparse product for all matrices: customers x N_CELLS cells times N_CELLS x 2M
    weights.
    """
    if not matrices:
        return np.zeros((len(blobs), 0)), np.zeros((len(blobs), 0))
    w = np.concatenate([_weights(m) for m in matrices], axis=1)
    out = np.asarray(_csr(blobs) @ w) if blobs else np.zeros((0, w.shape[1]))
    return out[:, 0::2], out[:, 1::2]


_Key = tuple[str, str, int]
"""A matrix version in the cache: (load, statistic, version)."""


def _key(m: StoredMatrix) -> _Key:
    return (m.matrix.load, m.matrix.statistic, m.version)


@dataclass
class ScoreCache:
    """Every customer's score per matrix version, kept in step with the database.

    One per :class:`Database` and process; thread-safe. ``watermark`` is the
    largest ``change_seq`` read so far.
    """

    watermark: int | None = None
    pos: dict[int, int] = field(default_factory=dict)
    vehicle_id: list[str] = field(default_factory=list)
    distance_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    scores: dict[_Key, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    matrices: dict[_Key, DamageMatrix] = field(default_factory=dict)
    lock: threading.Lock = field(default_factory=threading.Lock)

    @staticmethod
    def of(db: Database) -> ScoreCache:
        cache = db.derived.setdefault("ranking", ScoreCache())
        if not isinstance(cache, ScoreCache):  # only this module writes the key
            raise TypeError("db.derived['ranking'] is not a ScoreCache")
        return cache

    def refresh(self, db: Database, stored: Sequence[StoredMatrix]) -> None:
        """Bring the cache up to date for these matrices (call with ``lock`` held)."""
        keys = {_key(m): m.matrix for m in stored}
        if self.watermark is None or any(k not in self.scores for k in keys):
            # keep scoring the series cached before, unless a newer version replaces one
            newest = {(load, stat): v for load, stat, v in keys}
            kept = {k: m for k, m in self.matrices.items()
                    if k not in keys and newest.get(k[:2], -1) < k[2]}
            self._rebuild(db, {**kept, **keys})
            return
        with db.session() as s:
            rows = repo.ranking_rows(s, changed_after=self.watermark)
        self._drop([i for i in rows.emptied if i in self.pos])
        self.watermark = max(self.watermark, rows.max_change_seq)
        if not rows.id:
            return
        new = [i for i in rows.id if i not in self.pos]
        if new:
            start = len(self.vehicle_id)
            self.pos.update((cid, start + k) for k, cid in enumerate(new))
            self.vehicle_id.extend([""] * len(new))
            grow = np.zeros(len(new))
            self.distance_m = np.concatenate([self.distance_m, grow])
            self.scores = {k: (np.concatenate([a, grow]), np.concatenate([b, grow]))
                           for k, (a, b) in self.scores.items()}
        at = np.array([self.pos[i] for i in rows.id])
        for k, vid in zip(at.tolist(), rows.vehicle_id, strict=True):
            self.vehicle_id[k] = vid
        self.distance_m[at] = rows.distance_m
        ordered = list(self.scores)
        score, unc = score_cells(rows.cells, [self.matrices[k] for k in ordered])
        for j, k in enumerate(ordered):
            self.scores[k][0][at] = score[:, j]
            self.scores[k][1][at] = unc[:, j]

    def _drop(self, customer_ids: list[int]) -> None:
        """Forget customers that have no log any more (their logs or they were erased)."""
        if not customer_ids:
            return
        keep = np.ones(len(self.vehicle_id), dtype=bool)
        keep[[self.pos[i] for i in customer_ids]] = False
        ids = np.empty(len(self.vehicle_id), dtype=np.int64)  # position -> customer id
        ids[list(self.pos.values())] = list(self.pos.keys())
        self.pos = {int(cid): k for k, cid in enumerate(ids[keep].tolist())}
        self.vehicle_id = [v for v, kept in zip(self.vehicle_id, keep.tolist(), strict=True)
                           if kept]
        self.distance_m = self.distance_m[keep]
        self.scores = {k: (a[keep], b[keep]) for k, (a, b) in self.scores.items()}

    def _rebuild(self, db: Database, keys: dict[_Key, DamageMatrix]) -> None:
        with db.session() as s:
            rows = repo.ranking_rows(s)
        ordered = list(keys)
        score, unc = score_cells(rows.cells, [keys[k] for k in ordered])
        self.pos = {cid: k for k, cid in enumerate(rows.id)}
        self.vehicle_id = rows.vehicle_id
        self.distance_m = np.asarray(rows.distance_m, dtype=float)
        self.scores = {k: (score[:, j].copy(), unc[:, j].copy()) for j, k in enumerate(ordered)}
        self.matrices = dict(keys)
        self.watermark = rows.max_change_seq


def _window(score: np.ndarray, vehicle_id: list[str], start: int, stop: int) -> list[int]:
    """Positions of ranks start+1 .. stop in (descending score, ascending vehicle_id) order
    (NaN as the largest score: it must not break the order of the others)."""
    neg = np.where(np.isnan(score), -np.inf, -score)
    n = neg.size
    if stop <= start:
        return []
    if stop - start > n // 4:
        order = sorted(range(n), key=lambda i: (neg[i], vehicle_id[i]))
        return order[start:stop]
    part = np.partition(neg, [start, stop - 1])
    lo, hi = part[start], part[stop - 1]
    better = int(np.count_nonzero(neg < lo))
    cand = np.flatnonzero((neg >= lo) & (neg <= hi)).tolist()
    cand.sort(key=lambda i: (neg[i], vehicle_id[i]))
    return cand[start - better:stop - better]


def warm_cache(db: Database) -> int:
    """Score every customer with the newest matrix of every series now, so that the next
    ranking only reads the customers changed since; the number of customers.

    ``fleet serve`` calls it in the background when a worker starts and after a new
    matrix version is stored: the first read of a million customers takes seconds,
    a ranking from the warm cache tens of milliseconds.
    """
    stored = list_matrices(db)
    cache = ScoreCache.of(db)
    with cache.lock:
        if stored:
            cache.refresh(db, stored)
        return len(cache.vehicle_id)


def loads_of_kind(db: Database, kind: str, statistic: str = DEFAULT_STATISTIC) -> list[str]:
    """Every load that has a stored matrix of ``kind`` (vertical, lateral, longitudinal)
    in the ``statistic`` series, by name; :class:`InvalidDocument` if there is none."""
    if kind not in KINDS:
        raise InvalidDocument(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
    loads = [m.matrix.load for m in list_matrices(db, statistic) if m.matrix.kind == kind]
    if not loads:
        raise InvalidDocument(
            f"no {kind} damage matrix of the {statistic} series is stored: build and import "
            f"them with 'motoprofile replay damage-matrix --kind {kind} -o M' and "
            "'motoprofile fleet matrices import M/*.json'")
    return loads


def rank_customers(db: Database, loads: Sequence[str], percentile: float = 95.0, *,
                   statistic: str = DEFAULT_STATISTIC, per_1000_km: bool = False,
                   limit: int | None = None) -> list[Ranking]:
    """Rankings of every customer for each of ``loads`` with the newest matrix of
    ``statistic`` (see the module docstring)."""
    if not loads:
        raise InvalidDocument("name at least one load: ?load=fz_front_n")
    nearest_rank(percentile, 1)  # checks the range before any work
    stored = [get_matrix(db, load, statistic=statistic) for load in dict.fromkeys(loads)]
    cache = ScoreCache.of(db)
    out = []
    with cache.lock:
        cache.refresh(db, stored)
        n = len(cache.vehicle_id)
        km = cache.distance_m / 1e6
        for m in stored:
            score, unc = cache.scores[_key(m)]
            if per_1000_km:
                with np.errstate(over="ignore"):  # a tiny distance: an infinite score, shown
                    score = np.divide(score, km, out=np.zeros_like(score), where=km > 0)
            shown = _window(score, cache.vehicle_id, 0, n if limit is None else min(limit, n))
            ranked = tuple(Ranked(cache.vehicle_id[i], float(score[i]), r + 1, int(unc[i]),
                                  float(cache.distance_m[i])) for r, i in enumerate(shown))
            design = None
            if n:
                rank = n - nearest_rank(percentile, n) + 1
                (i,) = _window(score, cache.vehicle_id, rank - 1, rank)
                design = DesignRelevant(cache.vehicle_id[i], float(score[i]), rank)
            out.append(Ranking(m.matrix.load, m.matrix.kind, m.version, m.matrix.statistic,
                               percentile, per_1000_km, n, int(unc.sum()), ranked, design))
    return out

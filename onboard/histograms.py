"""Speed-binned histograms n_ij of seconds (thesis Eq. 4.2 and 5.6).

Three accumulators, fed once per second of riding:

* :class:`VerticalHistogram`: ISO 8608 class A..H (rows) x speed bin
  (columns), thesis Table 4.2.
* :class:`LateralHistogram`: curvature row x speed bin, thesis Table 5.2.
* :class:`LongitudinalHistogram`: longitudinal acceleration row x speed bin
  (the braking and acceleration matrices the thesis' outlook asks for,
  Section 5.5).

Both count seconds (``counts``) and keep the distance travelled in each cell
beside them (``distance_m``). Axes, shared with the damage matrices so that a
ranking is a cell-by-cell product:

* Speed bins: centres 5, 10, ..., 60 m/s (Section 4.2.2). A second belongs to
  the nearest centre; a speed exactly between two centres goes to the higher
  one. Below 2.5 m/s is standstill and not counted; above 62.5 m/s goes to the
  last bin and is also counted in ``above_top_speed_s``.
* Lateral rows: ``c_i = g / v_i^2`` for the same speed centres, in descending
  order as in Table 5.2 (0.3924, 0.0981, 0.0436, ... 1/m). The axis uses
  ``g = 9.81 m/s^2``, as the thesis does, so the numbers match its table
  (curvature itself is computed with 9.80665 in :mod:`onboard.curves`). A
  curvature magnitude belongs to the nearest row in log space (boundaries at
  geometric means; a tie goes to the larger curvature); anything above the
  top row goes to it and anything straighter than the smallest row (0.0027
  1/m) goes to the smallest row, as it is still a curve. A cell is valid only
  if ``v_j^2 c_i <= 1 g`` (with a 1e-9 relative tolerance so the diagonal is
  valid); seconds landing in invalid cells stay in ``counts`` and are also
  reported as ``invalid_cell_s`` (the fleet has no damage score there).
* Longitudinal rows: mean longitudinal accelerations of a second (from the
  speed signal, :mod:`onboard.longitudinal`) at the centres ``-1 g, -0.8 g,
  ..., 0, ..., +1 g`` in steps of 0.2 g (braking first; ``g = 9.81 m/s^2``
  as for the lateral axis), in m/s^2. An acceleration belongs to the nearest
  centre, one exactly between two goes to the larger magnitude; beyond the
  outer centres it goes to the outer row. The 0 row (``|a| < 0.1 g``) is
  steady riding. Every cell is valid. A count is a second with a mean speed
  of at least 2.5 m/s and an acceleration (a second without one, e.g. in a
  gap of the speed signal, is not counted).

Chunk invariance: ``add`` processes seconds in order with ``np.add.at`` on the
running matrices, so any split of the same per-second stream gives identical
counts and bit-identical distances.

Imports numpy, the standard library and :mod:`onboard.errors` only.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Self

import numpy as np

from onboard.constants import STANDSTILL_MPS
from onboard.errors import InputError, SchemaError
from onboard.iso8608 import CLASSES

__all__ = [
    "HISTOGRAM_KINDS",
    "LATERAL_AXIS_G_MPS2",
    "LATERAL_ROWS_1PM",
    "LONGITUDINAL_ROWS_MPS2",
    "ROAD_CLASSES",
    "SPEED_BINS_MPS",
    "STANDSTILL_MPS",
    "TOP_SPEED_EDGE_MPS",
    "HistogramTable",
    "LateralHistogram",
    "LongitudinalHistogram",
    "VerticalHistogram",
    "lateral_row_index",
    "lateral_valid_cells",
    "longitudinal_row_index",
    "rows_of",
    "speed_bin_index",
    "validate_histogram_json",
]

SPEED_BINS_MPS: tuple[float, ...] = tuple(5.0 * j for j in range(1, 13))
"""Speed-bin centres in m/s (thesis Section 4.2.2)."""
TOP_SPEED_EDGE_MPS = 62.5
"""Upper edge of the last speed bin in m/s; faster seconds still count there."""
ROAD_CLASSES: tuple[str, ...] = CLASSES
"""Rows of the vertical histogram: the ISO 8608 classes (:data:`onboard.iso8608.CLASSES`),
index 0 = A."""
LATERAL_AXIS_G_MPS2 = 9.81
"""g used for the lateral axis, as in thesis Table 5.2."""
LATERAL_ROWS_1PM: tuple[float, ...] = tuple(LATERAL_AXIS_G_MPS2 / v**2 for v in SPEED_BINS_MPS)
"""Lateral rows in 1/m, descending: 1 g at each speed centre (Table 5.2)."""
LONGITUDINAL_ROWS_MPS2: tuple[float, ...] = tuple(LATERAL_AXIS_G_MPS2 * 0.2 * k
                                                  for k in range(-5, 6))
"""Longitudinal rows in m/s^2, ascending: -1 g (hardest braking) .. +1 g in 0.2 g steps."""
HISTOGRAM_KINDS: tuple[str, ...] = ("vertical", "lateral", "longitudinal")
"""The histograms of a classified log (``longitudinal`` since it is computed onboard)."""

_N_SPEED = len(SPEED_BINS_MPS)
_ROW_BOUNDS_ASC = np.sqrt(np.asarray(LATERAL_ROWS_1PM[:-1]) * np.asarray(LATERAL_ROWS_1PM[1:]))[
    ::-1
]
_VALID_TOL = 1e-9
_ROWS_RTOL = 1e-9


def speed_bin_index(speed_mps: np.ndarray | float) -> np.ndarray:
    """Speed-bin index 0..11 (centres 5..60 m/s) of each speed; -1 for standstill or NaN.

    ``speed_mps`` in m/s; returns an int64 array of the same shape. Speeds
    below 2.5 m/s, NaN and inf give -1; speeds above 62.5 m/s give 11.
    """
    v = np.asarray(speed_mps, dtype=float)
    ok = np.isfinite(v) & (v >= STANDSTILL_MPS)
    j = np.floor((np.where(ok, v, STANDSTILL_MPS) - STANDSTILL_MPS) / 5.0)
    j = np.clip(j, 0, _N_SPEED - 1)
    return np.where(ok, j, -1).astype(np.int64)


def lateral_row_index(curvature_1pm: np.ndarray | float) -> np.ndarray:
    """Lateral row index 0..11 (0 = 0.3924 1/m) of each curvature; -1 for none.

    Uses ``|curvature_1pm|`` (1/m; direction does not matter); NaN, inf and
    0 (straight) give -1. Nearest row in log space, clipped to the axis.
    """
    c = np.abs(np.asarray(curvature_1pm, dtype=float))
    ok = np.isfinite(c) & (c > 0.0)
    above = _ROW_BOUNDS_ASC.size - np.searchsorted(_ROW_BOUNDS_ASC, np.where(ok, c, 1.0), "right")
    return np.where(ok, above, -1).astype(np.int64)


def longitudinal_row_index(accel_mps2: np.ndarray | float) -> np.ndarray:
    """Longitudinal row index 0..10 (0 = -1 g) of each acceleration in m/s^2; -1 for NaN.

    Nearest centre of :data:`LONGITUDINAL_ROWS_MPS2`; exactly between two, the
    larger magnitude; beyond the outer centres, the outer row.
    """
    a = np.asarray(accel_mps2, dtype=float)
    ok = np.isfinite(a)
    step = LATERAL_AXIS_G_MPS2 * 0.2
    x = np.where(ok, a, 0.0) / step
    # round half away from zero: a tie goes to the harder braking or acceleration
    k = np.sign(x) * np.floor(np.abs(x) + 0.5)
    k = np.clip(k, -5, 5) + 5
    return np.where(ok, k, -1).astype(np.int64)


def rows_of(kind: str) -> tuple[str, ...] | tuple[float, ...]:
    """The row labels of a histogram ``kind``: classes, curvatures (1/m) or
    accelerations (m/s^2)."""
    if kind == "vertical":
        return ROAD_CLASSES
    if kind == "lateral":
        return LATERAL_ROWS_1PM
    if kind == "longitudinal":
        return LONGITUDINAL_ROWS_MPS2
    raise InputError(f"histogram kind must be one of {', '.join(HISTOGRAM_KINDS)}, got "
                     f"{kind!r}")


def lateral_valid_cells() -> np.ndarray:
    """Boolean 12 x 12 mask of the lateral cells with ``v_j^2 c_i <= 1 g`` (rows x speeds)."""
    c = np.asarray(LATERAL_ROWS_1PM)[:, None]
    v = np.asarray(SPEED_BINS_MPS)[None, :]
    return v * v * c <= LATERAL_AXIS_G_MPS2 * (1.0 + _VALID_TOL)


_LATERAL_VALID = lateral_valid_cells()


@dataclass(frozen=True)
class HistogramTable:
    """An immutable snapshot of a histogram, as stored in a classified log.

    ``kind`` is ``"vertical"`` (8 rows A..H), ``"lateral"`` (12 curvature
    rows) or ``"longitudinal"`` (11 acceleration rows); ``counts_s`` are whole
    seconds, ``distance_m`` metres, both
    rows x speed bins; ``above_top_speed_s`` seconds faster than 62.5 m/s
    (included in the last column).
    """

    kind: str
    counts_s: tuple[tuple[int, ...], ...]
    distance_m: tuple[tuple[float, ...], ...]
    above_top_speed_s: int = 0

    def __post_init__(self) -> None:
        if self.kind not in HISTOGRAM_KINDS:
            raise InputError(f"histogram kind must be one of {', '.join(HISTOGRAM_KINDS)}, "
                             f"got {self.kind!r}")
        shape = (len(self.rows), _N_SPEED)
        for name in ("counts_s", "distance_m"):
            if np.asarray(getattr(self, name)).shape != shape:
                raise InputError(f"{self.kind} histogram: {name} must have shape {shape}")

    @property
    def rows(self) -> tuple[str, ...] | tuple[float, ...]:
        """Row labels: class letters, curvatures in 1/m or accelerations in m/s^2."""
        return rows_of(self.kind)

    @property
    def speed_bins_mps(self) -> tuple[float, ...]:
        """Column centres in m/s."""
        return SPEED_BINS_MPS

    @property
    def total_s(self) -> int:
        """All counted seconds."""
        return int(sum(map(sum, self.counts_s)))

    @property
    def invalid_cell_s(self) -> int:
        """Seconds in cells outside ``v^2 c <= 1 g`` (always 0 but for lateral)."""
        if self.kind != "lateral":
            return 0
        return int(np.asarray(self.counts_s, dtype=np.int64)[~_LATERAL_VALID].sum())

    def counts_array(self) -> np.ndarray:
        """``counts_s`` as an int64 array."""
        return np.asarray(self.counts_s, dtype=np.int64).reshape(len(self.rows), _N_SPEED)

    def distance_array(self) -> np.ndarray:
        """``distance_m`` as a float array."""
        return np.asarray(self.distance_m, dtype=float).reshape(len(self.rows), _N_SPEED)

    @classmethod
    def total(cls, tables: Iterable[HistogramTable], kind: str) -> HistogramTable:
        """Cell-by-cell sum of tables of one kind (a customer's aggregate, say)."""
        n_rows = len(rows_of(kind))
        counts = np.zeros((n_rows, _N_SPEED), dtype=np.int64)
        dist = np.zeros((n_rows, _N_SPEED))
        above = 0
        for t in tables:
            if t.kind != kind:
                raise InputError(f"cannot add a {t.kind} histogram to {kind} histograms")
            counts += t.counts_array()
            dist += t.distance_array()
            above += t.above_top_speed_s
        return cls(kind, tuple(map(tuple, counts.tolist())), tuple(map(tuple, dist.tolist())),
                   above)

    def to_json(self) -> dict[str, Any]:
        """The histogram object of docs/architecture.md §4.8.

        ``rows``, ``speed_bins_mps``, ``counts``, plus ``distance_m``,
        ``above_top_speed_s`` (and ``invalid_cell_s`` for lateral)."""
        out: dict[str, Any] = {
            "rows": list(self.rows),
            "speed_bins_mps": [int(v) for v in SPEED_BINS_MPS],
            "counts": [list(r) for r in self.counts_s],
            "distance_m": [list(r) for r in self.distance_m],
            "above_top_speed_s": self.above_top_speed_s,
        }
        if self.kind == "lateral":
            out["invalid_cell_s"] = self.invalid_cell_s
        return out

    @classmethod
    def from_json(cls, d: Any, kind: str) -> HistogramTable:
        """Parse :meth:`to_json` output; raises :class:`SchemaError` listing every problem."""
        problems = validate_histogram_json(d, kind)
        if problems:
            raise SchemaError(f"{kind} histogram: " + "; ".join(problems))
        return cls(
            kind=kind,
            counts_s=tuple(tuple(int(x) for x in r) for r in d["counts"]),
            distance_m=tuple(tuple(float(x) for x in r) for r in d["distance_m"]),
            above_top_speed_s=int(d["above_top_speed_s"]),
        )


def _is_number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _is_distance(x: Any) -> bool:
    if not _is_number(x):
        return False
    try:
        return math.isfinite(x) and x >= 0
    except OverflowError:  # an int beyond any double
        return False


def _is_count(x: Any) -> bool:
    if not _is_number(x) or x < 0:
        return False
    if isinstance(x, int):
        return x < 2**63  # a count the int64 tables hold
    return math.isfinite(x) and x.is_integer() and x < 2.0**63


def validate_histogram_json(d: Any, kind: str, where: str = "") -> list[str]:
    """Every problem of a histogram JSON object of ``kind`` 'vertical', 'lateral' or
    'longitudinal'.

    ``where`` prefixes the messages (e.g. ``"histograms.vertical"``). Checks
    the axes, the shapes (8, 12 or 11 rows x 12), non-negative whole counts,
    non-negative finite distances, ``above_top_speed_s`` (a count no larger
    than the last column) and, for lateral, ``invalid_cell_s`` if present.
    """
    p = f"{where}." if where else ""
    if kind not in HISTOGRAM_KINDS:
        return [f"{where or 'histogram'}: unknown kind {kind!r}"]
    if not isinstance(d, Mapping):
        return [f"{where or kind + ' histogram'}: must be an object, got {type(d).__name__}"]
    problems: list[str] = []
    n_rows = len(rows_of(kind))
    for key in ("rows", "speed_bins_mps", "counts", "distance_m", "above_top_speed_s"):
        if key not in d:
            problems.append(f"{p}{key}: missing")
    rows = d.get("rows")
    if "rows" in d:
        if kind == "vertical":
            if rows != list(ROAD_CLASSES):
                problems.append(f"{p}rows: must be {list(ROAD_CLASSES)}, got {rows!r}")
        elif kind == "longitudinal":
            if not (isinstance(rows, list) and len(rows) == n_rows
                    and all(_is_number(r) for r in rows)
                    and np.allclose(rows, LONGITUDINAL_ROWS_MPS2, rtol=_ROWS_RTOL,
                                    atol=1e-12)):
                problems.append(
                    f"{p}rows: must be the accelerations -1 g .. +1 g in 0.2 g steps (m/s^2) "
                    f"{[round(r, 6) for r in LONGITUDINAL_ROWS_MPS2]}, got {rows!r}")
        elif not (
            isinstance(rows, list)
            and len(rows) == n_rows
            and all(_is_number(r) for r in rows)
            and np.allclose(rows, LATERAL_ROWS_1PM, rtol=_ROWS_RTOL, atol=0.0)
        ):
            problems.append(
                f"{p}rows: must be the Table 5.2 curvatures 9.81/v^2 in descending order "
                f"{[round(r, 6) for r in LATERAL_ROWS_1PM]}, got {rows!r}"
            )
    bins = d.get("speed_bins_mps")
    if "speed_bins_mps" in d and not (
        isinstance(bins, list)
        and len(bins) == _N_SPEED
        and all(_is_number(b) for b in bins)
        and np.allclose(bins, SPEED_BINS_MPS, rtol=0.0, atol=1e-9)
    ):
        problems.append(f"{p}speed_bins_mps: must be [5, 10, ..., 60], got {bins!r}")
    counts_ok = _check_matrix(d.get("counts"), "counts", n_rows, _is_count, p, problems) if (
        "counts" in d
    ) else False
    if "distance_m" in d:
        _check_matrix(
            d["distance_m"],
            "distance_m",
            n_rows,
            _is_distance,
            p,
            problems,
        )
    above = d.get("above_top_speed_s")
    if "above_top_speed_s" in d:
        if not _is_count(above):
            problems.append(f"{p}above_top_speed_s: must be a non-negative whole number")
        elif counts_ok and above > sum(r[-1] for r in d["counts"]):
            problems.append(
                f"{p}above_top_speed_s: {above} exceeds the {sum(r[-1] for r in d['counts'])} "
                "seconds of the last speed bin, where they are counted"
            )
    if kind == "lateral" and "invalid_cell_s" in d:
        inv = d["invalid_cell_s"]
        if not _is_count(inv):
            problems.append(f"{p}invalid_cell_s: must be a non-negative whole number")
        elif counts_ok:
            expected = int(np.asarray(d["counts"], dtype=float)[~_LATERAL_VALID].sum())
            if inv != expected:
                problems.append(
                    f"{p}invalid_cell_s: {inv} but the counts in cells with v^2 c > 1 g "
                    f"sum to {expected}"
                )
    return problems


_NUMBER_TYPES = frozenset({int, float})


def _matrix_ok_fast(m: list[Any], whole: bool) -> bool:
    """True when every row has the right length and every cell is a non-negative finite
    number (whole when ``whole``), checked with numpy; the cell-by-cell loop names the
    first problem when this says no."""
    if any(len(r) != _N_SPEED for r in m):
        return False
    if not set(map(type, itertools.chain.from_iterable(m))) <= _NUMBER_TYPES:
        return False
    try:
        a = np.array(m, dtype=float)
    except OverflowError:  # an int beyond any double
        return False
    if not (np.all(np.isfinite(a)) and np.all(a >= 0)):
        return False
    return not whole or bool(np.all((a == np.floor(a)) & (a < 2.0**63)))


def _check_matrix(
    m: Any, name: str, n_rows: int, ok: Any, p: str, problems: list[str]
) -> bool:
    if not (isinstance(m, list) and len(m) == n_rows and all(isinstance(r, list) for r in m)):
        problems.append(f"{p}{name}: must be a list of {n_rows} rows of {_N_SPEED} numbers")
        return False
    if _matrix_ok_fast(m, whole=name == "counts"):
        return True
    good = True
    for i, r in enumerate(m):
        if len(r) != _N_SPEED:
            problems.append(f"{p}{name}[{i}]: must have {_N_SPEED} columns, got {len(r)}")
            good = False
            continue
        for j, x in enumerate(r):
            if not ok(x):
                what = "whole number of seconds" if name == "counts" else "finite number"
                problems.append(f"{p}{name}[{i}][{j}]: must be a non-negative {what}, got {x!r}")
                good = False
    return good


class _Accumulator:
    """Shared state of the two histograms: counts, distance, seconds above top speed."""

    kind: ClassVar[str]
    n_rows: ClassVar[int]

    def __init__(self) -> None:
        self._counts = np.zeros((self.n_rows, _N_SPEED), dtype=np.int64)
        self._distance = np.zeros((self.n_rows, _N_SPEED))
        self._above = 0

    def _add_cells(self, row: np.ndarray, speed: np.ndarray, distance: np.ndarray) -> None:
        col = speed_bin_index(speed)
        take = (row >= 0) & (col >= 0)
        d = distance[take]
        if not np.all(np.isfinite(d) & (d >= 0.0)):
            raise InputError(
                f"{self.kind} histogram: distance_m must be finite and >= 0 for every counted "
                "second; give 0 where a second's distance is unknown"
            )
        r, c = row[take], col[take]
        np.add.at(self._counts, (r, c), 1)
        np.add.at(self._distance, (r, c), d)  # unbuffered, in order: chunk-invariant
        self._above += int(np.count_nonzero(speed[take] > TOP_SPEED_EDGE_MPS))

    @property
    def counts_s(self) -> np.ndarray:
        """Seconds per cell (copy), rows x speed bins, int64."""
        return self._counts.copy()

    @property
    def distance_m(self) -> np.ndarray:
        """Distance in m per cell (copy), rows x speed bins."""
        return self._distance.copy()

    @property
    def above_top_speed_s(self) -> int:
        """Counted seconds faster than 62.5 m/s (they are in the last column)."""
        return self._above

    @classmethod
    def from_table(cls, t: HistogramTable) -> Self:
        """An accumulator that continues from snapshot ``t``."""
        h = cls()
        h._load(t)
        return h

    @classmethod
    def from_json(cls, d: Any) -> Self:
        """An accumulator that continues from :meth:`to_json` output (SchemaError if bad)."""
        return cls.from_table(HistogramTable.from_json(d, cls.kind))

    def table(self) -> HistogramTable:
        """Immutable snapshot."""
        return HistogramTable(
            kind=self.kind,
            counts_s=tuple(tuple(int(x) for x in r) for r in self._counts),
            distance_m=tuple(tuple(float(x) for x in r) for r in self._distance),
            above_top_speed_s=self._above,
        )

    def to_json(self) -> dict[str, Any]:
        """The histogram object of docs/architecture.md §4.8 (:meth:`HistogramTable.to_json`)."""
        return self.table().to_json()

    def _load(self, t: HistogramTable) -> None:
        if t.kind != self.kind:
            raise InputError(f"cannot load a {t.kind} histogram into a {self.kind} one")
        self._counts = t.counts_array().copy()
        self._distance = t.distance_array().copy()
        self._above = t.above_top_speed_s


def _broadcast(*arrays: Any) -> list[np.ndarray]:
    try:
        out = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, dtype=float)) for a in arrays))
    except ValueError as exc:
        raise InputError(f"histogram add: inputs do not broadcast ({exc})") from None
    return [np.ravel(a) for a in out]


class VerticalHistogram(_Accumulator):
    """Seconds per ISO 8608 class (A..H) x speed bin, with distance beside (Table 4.2)."""

    kind = "vertical"
    n_rows = len(ROAD_CLASSES)

    def add(
        self,
        class_index: np.ndarray | int,
        speed_mps: np.ndarray | float,
        distance_m: np.ndarray | float,
    ) -> None:
        """Count seconds: ``class_index`` 0..7 (A..H) or -1 (unclassified, skipped),
        mean ``speed_mps`` (m/s) and ``distance_m`` (m) of each second."""
        k, v, d = _broadcast(class_index, speed_mps, distance_m)
        if not np.all((k == np.round(k)) & (k >= -1) & (k < self.n_rows)):
            raise InputError(
                "vertical histogram: class_index must be whole numbers 0..7 (A..H) or -1 "
                "for an unclassified second"
            )
        self._add_cells(k.astype(np.int64), v, d)


class LongitudinalHistogram(_Accumulator):
    """Seconds per longitudinal acceleration row x speed bin, with distance beside."""

    kind = "longitudinal"
    n_rows = len(LONGITUDINAL_ROWS_MPS2)

    def add(
        self,
        accel_mps2: np.ndarray | float,
        speed_mps: np.ndarray | float,
        distance_m: np.ndarray | float,
    ) -> None:
        """Count seconds by mean longitudinal acceleration ``accel_mps2`` (m/s^2; NaN =
        none, skipped), mean ``speed_mps`` (m/s) and ``distance_m`` (m) of each second."""
        a, v, d = _broadcast(accel_mps2, speed_mps, distance_m)
        self._add_cells(longitudinal_row_index(a), v, d)


class LateralHistogram(_Accumulator):
    """Seconds per curvature row x speed bin, with distance beside (Table 5.2)."""

    kind = "lateral"
    n_rows = len(LATERAL_ROWS_1PM)

    def add(
        self,
        curvature_1pm: np.ndarray | float,
        speed_mps: np.ndarray | float,
        distance_m: np.ndarray | float,
    ) -> None:
        """Count seconds by mean ``|curvature_1pm|`` (1/m; NaN = not in a curve,
        skipped), mean ``speed_mps`` (m/s) and ``distance_m`` (m) of each second."""
        c, v, d = _broadcast(curvature_1pm, speed_mps, distance_m)
        self._add_cells(lateral_row_index(c), v, d)

    @property
    def invalid_cell_s(self) -> int:
        """Counted seconds in cells with ``v^2 c > 1 g`` (kept in ``counts_s`` too)."""
        return int(self._counts[~_LATERAL_VALID].sum())

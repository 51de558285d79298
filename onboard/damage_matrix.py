"""Damage-score matrices d_ij, schema ``motoprofile.damage-matrix/1``, and the ranking product.

A damage matrix gives, for one load (e.g. ``fz_front_n``), the pseudo-damage
of one second of riding in each cell of the histogram axes of
:mod:`onboard.histograms`: ISO 8608 class x speed bin for ``kind``
``"vertical"`` (thesis Table 4.2, values e.g. Table 4.6), curvature row x
speed bin for ``"lateral"`` (Table 5.2, values e.g. Table 5.3) or
longitudinal acceleration row x speed bin for ``"longitudinal"`` (braking
and acceleration, the thesis' outlook in Section 5.5). A cell is
``null`` where the thesis leaves it empty: special and misuse loads
(Fig. 4.10) that are not service load, and for lateral matrices every cell
with ``v_j^2 c_i > 1 g``, which must be null. Values are non-negative
pseudo-damages (sum of amplitudes^beta, usually normalised to a reference
cell, so unitless); ``statistic`` says which statistic of the per-second
damages the cell holds (median, min or max, Table 4.7), ``source`` where it
came from (the built-in model of :mod:`replay` or an MBS tool).

Document::

    {"schema": "motoprofile.damage-matrix/1", "load": "fz_front_n",
     "kind": "vertical", "rows": ["A", ..., "H"],
     "speed_bins_mps": [5, 10, ..., 60], "values": [[0.0, 0.04, ...], ...],
     "statistic": "median", "source": "thesis Table 4.6"}

Rows run in the order of the histogram axes (A first; the largest curvature
first), not in the printed order of the thesis tables (H on top).

:func:`damage_scores` is the ranking maths: the total damage score of each
customer k, ``d_tot(k) = sum_ij n_ij(k) d_ij`` over the cells with a value
(Eq. 4.2 for vertical, Eq. 5.6 for lateral matrices, whose ``J(i)`` limit
is exactly the set of non-null cells; the same product with a longitudinal
matrix), and the seconds each customer spent
in null cells, reported as uncovered exposure rather than counted as zero
damage.

Imports numpy, the standard library, :mod:`onboard.errors`,
:mod:`onboard.fileio` and :mod:`onboard.histograms`.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from onboard.errors import InputError, SchemaError
from onboard.fileio import FileErrors, read_json
from onboard.histograms import (
    LATERAL_ROWS_1PM,
    LONGITUDINAL_ROWS_MPS2,
    ROAD_CLASSES,
    SPEED_BINS_MPS,
    lateral_valid_cells,
)

__all__ = [
    "KINDS",
    "LOAD_NAME_RE",
    "SCHEMA",
    "STATISTICS",
    "TABLE_4_6_FZ_FRONT",
    "DamageMatrix",
    "DamageScores",
    "damage_scores",
    "from_json_dict",
    "read_damage_matrix",
    "to_json_dict",
    "validate_damage_matrix",
    "write_damage_matrix",
]

SCHEMA = "motoprofile.damage-matrix/1"
KINDS = ("vertical", "lateral", "longitudinal")
STATISTICS = ("median", "min", "max")

_: None = None
TABLE_4_6_FZ_FRONT: tuple[tuple[float | None, ...], ...] = (
    (0.00, 0.04, 0.23, 0.25, 0.33, 0.96, 1.18, 2.44, 3.35, 3.96, 10, 10),
    (0.02, 1.00, 6.84, 6.82, 13, 38, 71, 99, 114, 157, 302, 175),
    (0.38, 35, 151, 210, 422, 628, 896, 914, 1146, 709, 1358, 1234),
    (6.63, 598, 2096, 2407, 4056, 4271, 4509, 7289, 7649, 7563, _, _),
    (268, 4367, 10840, _, _, _, _, _, _, _, _, _),
    (833, 10981, _, _, _, _, _, _, _, _, _, _),
    (12292, 14415, _, _, _, _, _, _, _, _, _, _),
    (_, _, _, _, _, _, _, _, _, _, _, _),
)
"""Thesis Table 4.6: median damage scores of F_Z,ft normalised to class B at 10 m/s,
rows A..H x speed bins 5..60 m/s; None where the load is special or misuse (Fig. 4.10).
The example matrix of the API documentation and the benchmarks."""
del _
LOAD_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_.-]{0,63}$")
"""A load name: a letter, then up to 63 letters, digits, ``_ . -`` (it is a URL path part)."""

_SCHEMA_NAME = SCHEMA.rsplit("/", 1)[0]
_N_SPEED = len(SPEED_BINS_MPS)
_KEYS = ("load", "kind", "rows", "speed_bins_mps", "values", "statistic", "source")
_MAX_LISTED = 20


def _rows(kind: str) -> tuple[str, ...] | tuple[float, ...]:
    if kind == "vertical":
        return ROAD_CLASSES
    return LATERAL_ROWS_1PM if kind == "lateral" else LONGITUDINAL_ROWS_MPS2


@dataclass(frozen=True)
class DamageMatrix:
    """One damage-score matrix: ``values[i][j]`` for row i, speed bin j; None = not service load.

    Validated on construction (:class:`onboard.errors.InputError` says what is wrong).
    """

    load: str
    kind: str
    values: tuple[tuple[float | None, ...], ...]
    statistic: str = "median"
    source: str = ""

    def __post_init__(self) -> None:
        problems = validate_damage_matrix(_doc(self))
        if problems:
            raise InputError(_problem_text("invalid damage matrix", problems))

    @property
    def rows(self) -> tuple[str, ...] | tuple[float, ...]:
        """Row labels: class letters A..H, curvatures in 1/m (descending) or
        accelerations in m/s^2 (ascending)."""
        return _rows(self.kind)

    @property
    def speed_bins_mps(self) -> tuple[float, ...]:
        """Column centres in m/s."""
        return SPEED_BINS_MPS

    def values_array(self) -> np.ndarray:
        """``values`` as a float array, NaN in the null cells."""
        return np.array([[math.nan if x is None else x for x in r] for r in self.values],
                        dtype=float)

    def service_mask(self) -> np.ndarray:
        """Boolean array, True where the cell has a value (service load)."""
        return np.array([[x is not None for x in r] for r in self.values], dtype=bool)

    @classmethod
    def from_array(cls, load: str, kind: str, values: np.ndarray | Sequence[Sequence[Any]], *,
                   statistic: str = "median", source: str = "") -> DamageMatrix:
        """A matrix from an array-like with NaN (or None) in the null cells."""
        rows = [[None if x is None or (isinstance(x, float) and math.isnan(x)) else float(x)
                 for x in r] for r in np.asarray(values, dtype=object).tolist()]
        return cls(load, kind, tuple(map(tuple, rows)), statistic, source)


@dataclass(frozen=True)
class DamageScores:
    """Eq. 4.2 / 5.6 for K customers and one matrix.

    ``damage_score``: d_tot(k) over the service cells (the matrix's unit,
    usually normalised pseudo-damage); ``uncovered_s``: seconds each customer
    spent in null cells (no damage score there); ``counted_s``: seconds in
    service cells. All arrays of length K.
    """

    damage_score: np.ndarray
    uncovered_s: np.ndarray
    counted_s: np.ndarray


def damage_scores(counts_s: np.ndarray, matrix: DamageMatrix) -> DamageScores:
    """Total damage score of every customer: ``d_tot(k) = sum_ij n_ij(k) d_ij`` (Eq. 4.2, 5.6).

    ``counts_s`` are seconds per cell, shape (rows, 12) for one customer or
    (K, rows, 12) for K; rows are those of ``matrix.kind``. Null cells add
    nothing to the score; their seconds are returned as ``uncovered_s``.
    """
    n = np.asarray(counts_s)
    shape = (len(matrix.rows), _N_SPEED)
    if n.shape[-2:] != shape or n.ndim not in (2, 3):
        raise InputError(f"counts_s must have shape {shape} or (K, *{shape}) for a "
                         f"{matrix.kind} matrix, got {n.shape}")
    flat = n.reshape(-1, shape[0] * shape[1]).astype(np.float64)
    d = matrix.values_array().ravel()
    service = np.isfinite(d)
    score = flat[:, service] @ d[service]
    counted = flat[:, service].sum(axis=1)
    uncovered = flat[:, ~service].sum(axis=1)
    if n.ndim == 2:
        score, counted, uncovered = score[:1], counted[:1], uncovered[:1]
    return DamageScores(damage_score=score, uncovered_s=uncovered, counted_s=counted)


def _doc(m: DamageMatrix) -> dict[str, Any]:
    return {
        "schema": SCHEMA,
        "load": m.load,
        "kind": m.kind,
        "rows": list(_rows(m.kind)) if m.kind in KINDS else [],
        "speed_bins_mps": [int(v) for v in SPEED_BINS_MPS],
        "values": [list(r) for r in m.values],
        "statistic": m.statistic,
        "source": m.source,
    }


def to_json_dict(m: DamageMatrix) -> dict[str, Any]:
    """The JSON document of a matrix (``null`` in the cells without a value)."""
    return _doc(m)


def _is_value(x: Any) -> bool:
    return (isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)
            and x >= 0)


def validate_damage_matrix(d: Any) -> list[str]:
    """Every problem of a damage-matrix JSON document (empty list: valid).

    Checks the schema version, the load name (:data:`LOAD_NAME_RE`), kind,
    statistic, source, that ``rows`` and ``speed_bins_mps`` are exactly the
    histogram axes, the shape (8, 12 or 11 rows x 12), that every value is a
    finite number >= 0 or null, that at least one cell has a value and, for
    lateral matrices, that every cell with ``v^2 c > 1 g`` is null. Unknown
    keys are errors, so a misspelt key is not silently ignored.
    """
    if not isinstance(d, Mapping):
        return [f"the document must be a JSON object, got {type(d).__name__}"]
    schema = d.get("schema")
    if schema != SCHEMA:
        if isinstance(schema, str) and schema.startswith(_SCHEMA_NAME + "/"):
            return [f"schema {schema!r} is not supported: this motoprofile reads {SCHEMA!r}; "
                    "upgrade motoprofile to read this matrix"]
        return [f"schema is {schema!r}: not a motoprofile damage matrix (expected {SCHEMA!r})"]
    problems = [f"{k}: missing" for k in _KEYS if k not in d]
    problems += [f"{k}: unknown key (allowed: schema, {', '.join(_KEYS)})"
                 for k in d if k not in (*_KEYS, "schema")]
    load = d.get("load")
    if "load" in d and not (isinstance(load, str) and LOAD_NAME_RE.match(load)):
        problems.append(f"load: must be a name like 'fz_front_n' (a letter, then up to 63 "
                        f"letters, digits, '_', '.', '-'), got {load!r}")
    kind = d.get("kind")
    if "kind" in d and kind not in KINDS:
        problems.append(f"kind: must be 'vertical', 'lateral' or 'longitudinal', got {kind!r}")
    if "statistic" in d and d["statistic"] not in STATISTICS:
        problems.append(f"statistic: must be one of {list(STATISTICS)}, got {d['statistic']!r}")
    if "source" in d and not (isinstance(d["source"], str) and len(d["source"]) <= 500):
        problems.append("source: must be a string of at most 500 characters")
    bins = d.get("speed_bins_mps")
    if "speed_bins_mps" in d and not (
        isinstance(bins, list) and len(bins) == _N_SPEED
        and all(_is_value(b) for b in bins)
        and np.allclose(bins, SPEED_BINS_MPS, rtol=0.0, atol=1e-9)
    ):
        problems.append(f"speed_bins_mps: must be [5, 10, ..., 60], got {bins!r}")
    if kind not in KINDS:
        return problems
    rows = d.get("rows")
    want = _rows(kind)
    if "rows" in d:
        if kind == "vertical":
            ok = rows == list(ROAD_CLASSES)
        else:
            ok = (isinstance(rows, list) and len(rows) == len(want)
                  and all(isinstance(r, int | float) and not isinstance(r, bool)
                          and math.isfinite(r) for r in rows)
                  and np.allclose(rows, want, rtol=1e-3, atol=1e-9))
        if not ok:
            shown = list(want) if kind == "vertical" else [round(float(r), 4) for r in want]
            problems.append(f"rows: a {kind} matrix must have the rows {shown} "
                            f"(histogram axes, in this order), got {rows!r}")
    values = d.get("values")
    if "values" in d:
        problems += _value_problems(values, kind)
    return problems


def _value_problems(values: Any, kind: str) -> list[str]:
    n_rows = len(_rows(kind))
    if not (isinstance(values, list) and len(values) == n_rows
            and all(isinstance(r, list) for r in values)):
        return [f"values: must be a list of {n_rows} rows of {_N_SPEED} numbers or null"]
    problems: list[str] = []
    valid = lateral_valid_cells() if kind == "lateral" else np.ones((n_rows, _N_SPEED), bool)
    any_value = False
    for i, r in enumerate(values):
        if len(r) != _N_SPEED:
            problems.append(f"values[{i}]: must have {_N_SPEED} columns, got {len(r)}")
            continue
        for j, x in enumerate(r):
            if x is None:
                continue
            if not _is_value(x):
                problems.append(f"values[{i}][{j}]: must be a finite number >= 0 or null, "
                                f"got {x!r}")
            elif not valid[i, j]:
                problems.append(f"values[{i}][{j}]: must be null: v^2 c > 1 g at "
                                f"{SPEED_BINS_MPS[j]:g} m/s and {LATERAL_ROWS_1PM[i]:.4f} 1/m "
                                "(Table 5.2 is filled on and below the diagonal only)")
            else:
                any_value = True
    if not problems and not any_value:
        problems.append("values: every cell is null; give at least one damage score")
    return problems


def _problem_text(head: str, problems: list[str]) -> str:
    shown = problems[:_MAX_LISTED]
    more = len(problems) - len(shown)
    return f"{head}: " + "; ".join(shown) + (f"; ... and {more} more problem(s)" if more else "")


def from_json_dict(d: Any) -> DamageMatrix:
    """A :class:`DamageMatrix` from its JSON document; :class:`SchemaError` lists every problem."""
    problems = validate_damage_matrix(d)
    if problems:
        raise SchemaError(_problem_text("invalid damage matrix", problems))
    values = tuple(tuple(None if x is None else float(x) for x in r) for r in d["values"])
    return DamageMatrix(d["load"], d["kind"], values, d["statistic"], d["source"])


def write_damage_matrix(path: str | Path, m: DamageMatrix) -> None:
    """Write a matrix as JSON (UTF-8, one row of values per line for reading by eye)."""
    doc = to_json_dict(m)
    body = ",\n    ".join(json.dumps(r, allow_nan=False) for r in doc["values"])
    head = {k: v for k, v in doc.items() if k != "values"}
    text = json.dumps(head, allow_nan=False)[:-1] + f', "values": [\n    {body}\n]}}\n'
    Path(path).write_text(text, encoding="utf-8")


def read_damage_matrix(path: str | Path) -> DamageMatrix:
    """Read and validate a matrix file; :class:`SchemaError` for bad content,
    :class:`InputError` for a missing file."""
    p = Path(path)
    d = read_json(p, _MATRIX_FILE, parse_constant=_reject_constant)
    try:
        return from_json_dict(d)
    except SchemaError as exc:
        raise SchemaError(f"{p}: {exc}") from None


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not valid JSON; write null for a cell without a value")


_MATRIX_FILE = FileErrors(InputError, invalid=SchemaError, invalid_message="not a JSON document",
                          invalid_hint="is it a damage matrix?")

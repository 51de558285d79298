"""The classified log, schema ``motoprofile.classified-log/1``.

What a motorcycle uploads after a ride: per-second road classes, curves and
the two histograms n_ij (thesis Eq. 4.2, 5.6), keyed by ``log_id`` so the
fleet stores it exactly once. Plain frozen dataclasses inside; JSON only at
the boundary (:func:`to_json_dict`, :func:`from_json_dict`,
:func:`write_classified_log`, :func:`read_classified_log`), checked by
:func:`validate_classified_log`, which lists every problem. JSON is written
with ``allow_nan=False``: NaN becomes ``null`` where a field allows it
(``speed_mps``, ``curvature_1pm`` of a second) and is an error elsewhere.

Document (top level): ``schema``, ``log_id``, ``vehicle_id``, ``start_time``
(ISO 8601 UTC, written with ``Z``), ``duration_s``, ``distance_m``,
``vehicle_model`` {``name``, ``fingerprint`` (sha256 hex), any other keys},
``software``, ``classifier`` (settings object), ``seconds`` [{``t_s``,
``distance_m``, ``speed_mps``, ``class``, ``reason``, ``curvature_1pm``,
optional ``gd_n0_m3`` and ``class_margin_dec``}],
``curves`` [the :class:`onboard.curves.Curve` fields], ``histograms``
{``vertical``, ``lateral``} (see :mod:`onboard.histograms`),
``rejected_frames`` {reason: count}, ``unclassified_seconds`` {reason: count},
optional ``gps`` (object). ``curvature_1pm`` of a second is the mean |c| in
1/m inside curves (null outside); the lateral histogram must be the one these
per-second values give (:func:`histograms_from_records`). A classified second
may carry how sure its class is (added without a new schema version:
older logs have neither key and stay valid): ``gd_n0_m3``,
the classifier's estimate of ``G_d(n0)`` in m^3 (> 0), and
``class_margin_dec``, its margin to the nearer class boundary in decades
(>= 0, :func:`onboard.roughness.class_margin_dec`); both absent or null where
the second has no class. The classifier writes them to 4 significant digits
and 0.001 decade, which also keeps a log the same whatever chunks its
samples came in (the spectra of a batch of windows may differ in the last
bit).

Longitudinal (added without a new schema version, as the certainty keys):
a second may carry ``accel_lon_mps2``, its mean longitudinal acceleration in
m/s^2 from the speed signal (:mod:`onboard.longitudinal`; absent or null
where there is none), and ``histograms`` may hold ``longitudinal``, the
acceleration x speed histogram those values give (the same check as the
lateral one). Every log this version writes has it. A log without it, from
an earlier motoprofile, is valid: :func:`log_notes` says that its seconds
have no longitudinal record (the fleet counts them as unmeasured in
longitudinal rankings, never as zero damage); a log whose seconds carry
accelerations must carry their histogram.

The document is closed: a key the schema does not name (at the top level, in
a record, a curve or the histograms) is refused, not dropped, so nothing but
the log is stored and a misspelt key is not lost silently. ``vehicle_model``
(beyond ``name`` and ``fingerprint``), ``classifier`` and ``gps`` are free
objects of plain JSON; the first two at most :data:`MAX_FREE_FORM_BYTES` of
JSON each. Every JSON text (a log, and any other document the fleet reads)
is nested at most :data:`MAX_JSON_DEPTH` deep, checked before it is parsed,
and names each key once per object (:func:`loads_checked`).

Physical bounds, what a motorcycle can do (each a generous limit, well
above what one does; a log outside them is refused whole, since its totals
would poison a customer's):

- a per-second ``speed_mps`` and a curve's ``mean_speed_mps`` are at most
  :data:`MAX_SPEED_MPS` (120 m/s, 432 km/h, above every motorcycle's top
  speed; the onboard resampler already rejects samples above 100 m/s);
- a per-second ``distance_m`` is at most :data:`MAX_SPEED_MPS` x 1 s, the
  log's ``distance_m`` at most :data:`MAX_SPEED_MPS` x ``duration_s`` and a
  curve's ``length_m`` at most :data:`MAX_SPEED_MPS` x its duration;
- per-second records start at least 1 s apart (each is one second; so there
  are no more records than seconds), and ``duration_s`` is at most
  :data:`MAX_DURATION_S` (a week: a ride, not a fleet's history);
- curvatures (per second and of curves) are at most
  :data:`MAX_CURVATURE_1PM` (10 1/m, a 0.1 m radius; the tightest turn of a
  motorcycle has a radius of about 2 m, the curve detector gives at most
  g tan(1.2 rad) / (2.5 m/s)^2 = 4 1/m);
- a per-second ``accel_lon_mps2`` is at most :data:`MAX_ACCEL_LON_MPS2`
  (20 m/s^2, 2 g) either way (braking records of racing motorcycles are
  about 1.5 g; the speed signal's resampler refuses larger jumps anyway);
- there are at most ``max(1, duration_s)`` curves (one a second) and each
  ``rejected_frames`` count is at most :data:`MAX_FRAMES_PER_S` x
  ``max(1 s, duration_s)``, with at most :data:`MAX_REASONS` reasons of at
  most 100 characters.

Every sum of such values is finite, and a customer's totals over any number
of logs stay far from overflow.

Imports the standard library, numpy, :mod:`onboard.errors`,
:mod:`onboard.fileio`, :mod:`onboard.curves` and :mod:`onboard.histograms`.
"""

from __future__ import annotations

import itertools
import json
import math
import operator
import re
import uuid
from collections import Counter
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from onboard import __version__
from onboard.curves import Curve
from onboard.errors import InputError, SchemaError
from onboard.fileio import FileErrors, read_bytes
from onboard.histograms import (
    ROAD_CLASSES,
    STANDSTILL_MPS,
    HistogramTable,
    LateralHistogram,
    LongitudinalHistogram,
    VerticalHistogram,
    validate_histogram_json,
)
from onboard.vehicle import vehicle_fingerprint

try:  # the one-pass record extractor, built at install (optional: _columns has a twin)
    from onboard import _records  # type: ignore[attr-defined]
except ImportError:  # pragma: no cover - no C compiler at install
    _records = None

__all__ = [
    "LOG_ID_NAMESPACE",
    "MAX_ACCEL_LON_MPS2",
    "MAX_CURVATURE_1PM",
    "MAX_DURATION_S",
    "MAX_FRAMES_PER_S",
    "MAX_FREE_FORM_BYTES",
    "MAX_JSON_DEPTH",
    "MAX_REASONS",
    "MAX_SPEED_MPS",
    "SCHEMA",
    "SOFTWARE",
    "ClassifiedLog",
    "LogHistograms",
    "SecondRecord",
    "VehicleModelRef",
    "classified_log_bytes",
    "curve_from_json",
    "curve_to_json",
    "format_utc",
    "from_json_dict",
    "histograms_from_records",
    "json_key_count",
    "json_text_shape",
    "loads_checked",
    "log_notes",
    "make_log_id",
    "read_classified_log",
    "second_from_json",
    "second_to_json",
    "summarise",
    "to_json_dict",
    "unmeasured_longitudinal",
    "validate_classified_log",
    "vehicle_fingerprint",
    "vehicle_id_problem",
    "write_classified_log",
]

SCHEMA = "motoprofile.classified-log/1"
SOFTWARE = f"motoprofile {__version__}"
"""Default value of ``software``."""
LOG_ID_NAMESPACE = uuid.uuid5(uuid.NAMESPACE_URL, "urn:motoprofile:classified-log")
"""UUID5 namespace of :func:`make_log_id` (fixed forever: ids must not change)."""

_SCHEMA_NAME = SCHEMA.rsplit("/", 1)[0]
_REASON_RE = re.compile(r"^[a-z][a-z0-9_-]{0,39}$")
_HEX64_RE = re.compile(r"^[0-9a-f]{64}$")
_CURVE_FIELDS = (
    "start_t_s",
    "end_t_s",
    "start_distance_m",
    "length_m",
    "mean_curvature_1pm",
    "max_curvature_1pm",
    "direction",
    "mean_speed_mps",
    "max_lean_rad",
)
_TOP_KEYS = (
    "log_id",
    "vehicle_id",
    "start_time",
    "duration_s",
    "distance_m",
    "vehicle_model",
    "software",
    "classifier",
    "seconds",
    "curves",
    "histograms",
    "rejected_frames",
    "unclassified_seconds",
)
_TOP_ALLOWED = frozenset(("schema", *_TOP_KEYS, "gps"))
_CERTAINTY_KEYS = ("gd_n0_m3", "class_margin_dec")
"""Optional keys of a classified second: how sure its class is (see the docstring)."""
_ACCEL_KEY = "accel_lon_mps2"
"""Optional key of a second: its mean longitudinal acceleration (see the docstring)."""
_RECORD_ALLOWED = frozenset(("t_s", "distance_m", "speed_mps", "class", "reason",
                             "curvature_1pm", *_CERTAINTY_KEYS, _ACCEL_KEY))
_HISTOGRAM_ALLOWED = {
    "vertical": frozenset(("rows", "speed_bins_mps", "counts", "distance_m",
                           "above_top_speed_s")),
    "lateral": frozenset(("rows", "speed_bins_mps", "counts", "distance_m",
                          "above_top_speed_s", "invalid_cell_s")),
    "longitudinal": frozenset(("rows", "speed_bins_mps", "counts", "distance_m",
                               "above_top_speed_s")),
}
_OPTIONAL_HISTOGRAMS = frozenset(("longitudinal",))
_TOL_S = 1e-6
_TOL_M = 1e-6
_MAX_LISTED = 20

MAX_SPEED_MPS = 120.0
"""Highest per-second or curve mean speed a log may hold, m/s (see the module docstring)."""
MAX_DURATION_S = 7 * 86400.0
"""Longest log, s (a week)."""
MAX_CURVATURE_1PM = 10.0
"""Largest curvature a log may hold, 1/m (a radius of 0.1 m)."""
MAX_ACCEL_LON_MPS2 = 20.0
"""Largest per-second longitudinal acceleration (either sign) a log may hold, m/s^2 (2 g)."""
MAX_FRAMES_PER_S = 100_000
"""Most rejected frames per second of log and reason (five saturated 1 Mbit/s CAN buses
carry about 100,000 frames a second)."""
MAX_REASONS = 256
"""Most reasons in ``rejected_frames``."""
MAX_FREE_FORM_BYTES = 65536
"""Largest JSON text of ``vehicle_model`` and of ``classifier``, bytes."""
MAX_JSON_DEPTH = 32
"""Deepest nesting of objects and arrays in a JSON text motoprofile reads (a classified
log needs 5 levels, a damage matrix 3; the free objects get the rest)."""


@dataclass(frozen=True)
class VehicleModelRef:
    """The vehicle model a log was classified with: ``name``, ``fingerprint``
    (sha256 hex of its canonical parameters, see :func:`vehicle_fingerprint`)
    and any further JSON-able keys in ``extra``."""

    name: str
    fingerprint: str
    extra: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class SecondRecord:
    """One second of riding.

    ``t_s``: start of the second in s from the log's start; ``distance_m``:
    travelled during it (m); ``speed_mps``: its mean speed (None if unknown);
    ``road_class``: "A".."H" or None, then ``reason`` says why (e.g.
    "standstill", "gap"), else ``reason`` is None; ``curvature_1pm``: mean
    |c| in 1/m of its samples inside curves, None if none is; ``gd_n0_m3``
    and ``class_margin_dec``: the class's ``G_d(n0)`` estimate (m^3) and its
    margin to the nearer class boundary (decades), None if not given;
    ``accel_lon_mps2``: its mean longitudinal acceleration in m/s^2 (None if
    there is none).
    """

    t_s: float
    distance_m: float
    speed_mps: float | None
    road_class: str | None
    reason: str | None = None
    curvature_1pm: float | None = None
    gd_n0_m3: float | None = None
    class_margin_dec: float | None = None
    accel_lon_mps2: float | None = None


@dataclass(frozen=True)
class LogHistograms:
    """The histograms of a log (seconds and distance per cell); ``longitudinal`` is None
    in a log of an earlier motoprofile, which did not measure it."""

    vertical: HistogramTable
    lateral: HistogramTable
    longitudinal: HistogramTable | None = None


@dataclass(frozen=True)
class ClassifiedLog:
    """A classified log (see the module docstring for the fields' meaning).

    ``start_time`` is a timezone-aware datetime; ``duration_s`` and
    ``distance_m`` cover the whole log. ``unclassified_seconds`` is derived
    from the records' reasons.
    """

    log_id: str
    vehicle_id: str
    start_time: datetime
    duration_s: float
    distance_m: float
    vehicle_model: VehicleModelRef
    classifier: Mapping[str, Any]
    seconds: tuple[SecondRecord, ...]
    curves: tuple[Curve, ...]
    histograms: LogHistograms
    rejected_frames: Mapping[str, int] = field(default_factory=dict)
    software: str = SOFTWARE
    gps: Mapping[str, Any] | None = None

    @property
    def unclassified_seconds(self) -> dict[str, int]:
        """Unclassified seconds by reason."""
        return dict(Counter(r.reason for r in self.seconds if r.road_class is None and r.reason))


def format_utc(t: datetime) -> str:
    """ISO 8601 in UTC with a ``Z`` (microseconds only when non-zero).

    Raises :class:`InputError` for a naive datetime (its zone is unknown).
    """
    if t.tzinfo is None or t.utcoffset() is None:
        raise InputError(
            f"start_time {t.isoformat()} has no time zone; give an aware datetime (UTC)"
        )
    u = t.astimezone(UTC)
    frac = f".{u.microsecond:06d}" if u.microsecond else ""
    return u.strftime("%Y-%m-%dT%H:%M:%S") + frac + "Z"


def _parse_aware(s: str) -> datetime | None:
    try:
        t = datetime.fromisoformat(s)
    except ValueError:
        return None
    return None if t.tzinfo is None or t.utcoffset() is None else t


def _parse_utc(s: str) -> datetime | None:
    t = _parse_aware(s)
    if t is None or t.utcoffset() != UTC.utcoffset(None):
        return None
    return t.astimezone(UTC)


def make_log_id(vehicle_id: str, start_time: datetime | str, source_digest: str) -> str:
    """Deterministic log id: UUID5 of vehicle, UTC start time and source digest.

    Re-classifying the same source (same ``source_digest``, e.g. the sha256
    of the CAN log) gives the same id, so the fleet stores it once.
    ``start_time`` may be an aware datetime or an ISO 8601 string with a UTC
    offset; every spelling of the same instant gives the same id.
    """
    if isinstance(start_time, str):
        parsed = _parse_aware(start_time)
        if parsed is None:
            raise InputError(
                f"start_time {start_time!r} is not an ISO 8601 time with a zone "
                "(e.g. 2024-05-01T10:00:00Z)"
            )
        start_time = parsed
    key = "\n".join((vehicle_id, format_utc(start_time), source_digest))
    return str(uuid.uuid5(LOG_ID_NAMESPACE, key))


def histograms_from_records(records: Iterable[SecondRecord], *,
                            longitudinal: bool = True) -> LogHistograms:
    """The histograms that per-second records give.

    A second counts in the vertical histogram if it has a class, in the
    lateral one if it has a curvature, in the longitudinal one if it has an
    acceleration; all need a speed of at least 2.5 m/s. ``longitudinal=False``
    leaves the longitudinal histogram out (a log of an earlier motoprofile).
    """
    recs = list(records)
    letter = {c: i for i, c in enumerate(ROAD_CLASSES)}

    def column(values: Iterable[float | None]) -> np.ndarray:
        return np.array([math.nan if x is None else x for x in values], dtype=float)

    return _histograms(
        column(r.speed_mps for r in recs),
        np.array([r.distance_m for r in recs], dtype=float),
        np.array([-1 if r.road_class is None else letter[r.road_class] for r in recs], dtype=int),
        column(r.curvature_1pm for r in recs),
        column(r.accel_lon_mps2 for r in recs) if longitudinal else None)


def _histograms(speed: np.ndarray, dist: np.ndarray, klass: np.ndarray,
                curv: np.ndarray, accel: np.ndarray | None = None) -> LogHistograms:
    vert, lat = VerticalHistogram(), LateralHistogram()
    lon = LongitudinalHistogram() if accel is not None else None
    if speed.size:
        vert.add(klass, speed, dist)
        lat.add(curv, speed, dist)
        if lon is not None and accel is not None:
            lon.add(accel, speed, dist)
    return LogHistograms(vertical=vert.table(), lateral=lat.table(),
                         longitudinal=lon.table() if lon is not None else None)


def unmeasured_longitudinal(speed_mps: Iterable[float | None],
                            distance_m: Iterable[float]) -> tuple[int, float]:
    """Seconds and distance (m) that a log without a longitudinal histogram would have
    counted in it: its records with a speed of at least 2.5 m/s. The fleet keeps them
    as the customer's unmeasured longitudinal exposure."""
    v = np.array([math.nan if x is None else x for x in speed_mps], dtype=float)
    d = np.asarray(list(distance_m), dtype=float)
    moving = np.isfinite(v) & (v >= STANDSTILL_MPS)
    return int(moving.sum()), float(d[moving].sum()) if d.size else 0.0


def _none_if_nan(x: float | None) -> float | None:
    return None if x is None or (isinstance(x, float) and math.isnan(x)) else x


def to_json_dict(log: ClassifiedLog) -> dict[str, Any]:
    """The JSON document of ``log``; raises :class:`SchemaError` if it would be invalid."""
    d: dict[str, Any] = {
        "schema": SCHEMA,
        "log_id": log.log_id,
        "vehicle_id": log.vehicle_id,
        "start_time": format_utc(log.start_time),
        "duration_s": log.duration_s,
        "distance_m": log.distance_m,
        "vehicle_model": {
            **dict(log.vehicle_model.extra),
            "name": log.vehicle_model.name,
            "fingerprint": log.vehicle_model.fingerprint,
        },
        "software": log.software,
        "classifier": dict(log.classifier),
        "seconds": [second_to_json(r) for r in log.seconds],
        "curves": [curve_to_json(c) for c in log.curves],
        "histograms": {
            "vertical": log.histograms.vertical.to_json(),
            "lateral": log.histograms.lateral.to_json(),
        },
        "rejected_frames": dict(log.rejected_frames),
        "unclassified_seconds": log.unclassified_seconds,
    }
    if log.histograms.longitudinal is not None:
        d["histograms"]["longitudinal"] = log.histograms.longitudinal.to_json()
    if log.gps is not None:
        d["gps"] = dict(log.gps)
    problems = validate_classified_log(d)
    if problems:
        raise SchemaError(_problem_text("cannot write the classified log", problems))
    return d


def from_json_dict(d: Any) -> ClassifiedLog:
    """A :class:`ClassifiedLog` from its JSON document; :class:`SchemaError` lists every problem."""
    problems = validate_classified_log(d)
    if problems:
        raise SchemaError(_problem_text("invalid classified log", problems))
    vm = d["vehicle_model"]
    start = _parse_utc(d["start_time"])
    if start is None:  # validated above; kept for the type checker
        raise SchemaError("start_time: not an ISO 8601 UTC time")
    return ClassifiedLog(
        log_id=d["log_id"],
        vehicle_id=d["vehicle_id"],
        start_time=start,
        duration_s=float(d["duration_s"]),
        distance_m=float(d["distance_m"]),
        vehicle_model=VehicleModelRef(
            name=vm["name"],
            fingerprint=vm["fingerprint"],
            extra={k: v for k, v in vm.items() if k not in ("name", "fingerprint")},
        ),
        software=d["software"],
        classifier=d["classifier"],
        seconds=tuple(second_from_json(r) for r in d["seconds"]),
        curves=tuple(curve_from_json(c) for c in d["curves"]),
        histograms=LogHistograms(
            vertical=HistogramTable.from_json(d["histograms"]["vertical"], "vertical"),
            lateral=HistogramTable.from_json(d["histograms"]["lateral"], "lateral"),
            longitudinal=HistogramTable.from_json(d["histograms"]["longitudinal"],
                                                  "longitudinal")
            if "longitudinal" in d["histograms"] else None,
        ),
        rejected_frames={k: int(v) for k, v in d["rejected_frames"].items()},
        gps=d.get("gps"),
    )


def second_to_json(r: SecondRecord) -> dict[str, Any]:
    """One per-second record as JSON (``class`` is the key of ``road_class``; the
    certainty keys and ``accel_lon_mps2`` only where they have a value)."""
    out = {
        "t_s": r.t_s,
        "distance_m": r.distance_m,
        "speed_mps": _none_if_nan(r.speed_mps),
        "class": r.road_class,
        "reason": r.reason,
        "curvature_1pm": _none_if_nan(r.curvature_1pm),
    }
    for key in (*_CERTAINTY_KEYS, _ACCEL_KEY):
        value = _none_if_nan(getattr(r, key))
        if value is not None:
            out[key] = value
    return out


def second_from_json(r: Mapping[str, Any]) -> SecondRecord:
    """A :class:`SecondRecord` from a validated JSON record."""
    return SecondRecord(
        t_s=float(r["t_s"]),
        distance_m=float(r["distance_m"]),
        speed_mps=None if r.get("speed_mps") is None else float(r["speed_mps"]),
        road_class=r.get("class"),
        reason=r.get("reason"),
        curvature_1pm=None if r.get("curvature_1pm") is None else float(r["curvature_1pm"]),
        **{k: None if r.get(k) is None else float(r[k]) for k in (*_CERTAINTY_KEYS,
                                                                   _ACCEL_KEY)},
    )


def curve_to_json(c: Curve) -> dict[str, Any]:
    """A curve as JSON (the :class:`onboard.curves.Curve` fields)."""
    return {k: getattr(c, k) for k in _CURVE_FIELDS}


def curve_from_json(c: Mapping[str, Any]) -> Curve:
    """A :class:`onboard.curves.Curve` from a validated JSON object."""
    return Curve(
        start_t_s=float(c["start_t_s"]),
        end_t_s=float(c["end_t_s"]),
        start_distance_m=float(c["start_distance_m"]),
        length_m=float(c["length_m"]),
        mean_curvature_1pm=float(c["mean_curvature_1pm"]),
        max_curvature_1pm=float(c["max_curvature_1pm"]),
        direction=str(c["direction"]),
        mean_speed_mps=float(c["mean_speed_mps"]),
        max_lean_rad=float(c["max_lean_rad"]),
    )


def classified_log_bytes(log: ClassifiedLog) -> bytes:
    """The file's bytes: compact JSON (UTF-8, ``allow_nan=False``) and a newline."""
    return (json.dumps(to_json_dict(log), allow_nan=False, separators=(",", ":"))
            + "\n").encode("utf-8")


def write_classified_log(path: str | Path, log: ClassifiedLog) -> None:
    """Write ``log`` (:func:`classified_log_bytes`) atomically: a reader, or a run that
    is interrupted, sees the whole old file or the whole new one, and a failed write
    leaves no temporary file behind (:func:`onboard.outfiles.atomic_write_bytes`)."""
    from onboard.outfiles import atomic_write_bytes

    atomic_write_bytes(path, classified_log_bytes(log))


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not valid JSON")


def read_classified_log(path: str | Path) -> ClassifiedLog:
    """Read and validate a classified log; :class:`SchemaError` for bad content.

    A truncated or otherwise unparsable file, NaN/Infinity tokens, an unknown
    schema version and every validation problem raise :class:`SchemaError`
    naming the file; a missing or unreadable file raises :class:`InputError`.
    """
    p = Path(path)
    raw = read_bytes(p, FileErrors(InputError))
    try:
        d = loads_checked(raw, lambda b: json.loads(b.decode("utf-8"),
                                                    parse_constant=_reject_constant))
    except SchemaError as exc:
        raise SchemaError(f"{p}: {exc}") from None
    except UnicodeDecodeError:
        raise SchemaError(f"{p}: not UTF-8 text; is this a classified log (.json)?") from None
    except json.JSONDecodeError as exc:
        raise SchemaError(
            f"{p}: not valid JSON ({exc.msg} at line {exc.lineno} column {exc.colno}); "
            "the file may be truncated: classify the source again"
        ) from None
    except ValueError as exc:
        raise SchemaError(f"{p}: {exc}") from None
    try:
        return from_json_dict(d)
    except SchemaError as exc:
        raise SchemaError(f"{p}: {exc}") from None


# -- JSON text ---------------------------------------------------------------------

_NOT_A_BRACKET = bytes(c for c in range(256) if c not in b"{}[]")
_OPENERS = np.frombuffer(b"{[", dtype=np.uint8)


def _text_shape_python(text: bytes) -> tuple[int, int]:
    """The specification of ``_records.text_shape`` (valid JSON only)."""
    # escaped backslashes, then escaped quotes: every quote left delimits a string
    plain = bytes(text).replace(b"\\\\", b"").replace(b'\\"', b"")
    outside = b"".join(plain.split(b'"')[::2])
    brackets = np.frombuffer(outside.translate(None, _NOT_A_BRACKET), dtype=np.uint8)
    steps = np.where(np.isin(brackets, _OPENERS), 1, -1)
    return int(np.cumsum(steps).max(initial=0)), outside.count(b":")


def _key_count_python(doc: Any) -> int:
    """The specification of ``_records.key_count`` (iterative: no depth limit)."""
    containers = (dict, list)
    total, stack = 0, [doc]
    while stack:
        x = stack.pop()
        if isinstance(x, dict):
            total += len(x)
            stack += [v for v in x.values() if isinstance(v, containers)]
        elif isinstance(x, list):
            stack += [v for v in x if isinstance(v, containers)]
    return total


def json_text_shape(text: bytes) -> tuple[int, int]:
    """``(depth, keys)`` of a JSON text: the deepest nesting of objects and arrays and
    the number of object keys (a key given twice in an object counts twice), in one
    pass over the bytes, parsing nothing. Meaningful for valid JSON."""
    if _records is not None:
        depth, keys = _records.text_shape(text)
        return int(depth), int(keys)
    return _text_shape_python(text)


def json_key_count(doc: Any) -> int:
    """The number of keys of every object in a parsed JSON value."""
    if _records is not None:
        return int(_records.key_count(doc))
    return _key_count_python(doc)


def _duplicate_keys(text: bytes) -> list[str]:
    """The keys given more than once in one object of ``text`` (the slow path, only when
    :func:`loads_checked` has found some)."""
    found: list[str] = []

    def pairs(items: list[tuple[str, Any]]) -> dict[str, Any]:
        seen: set[str] = set()
        for k, _ in items:
            if k in seen and k not in found:
                found.append(k)
            seen.add(k)
        return dict(items)

    try:
        json.loads(text, object_pairs_hook=pairs)
    except ValueError:  # accepted by the caller's parser only: no names, the count stands
        pass
    return found


def loads_checked(text: bytes, loads: Any) -> Any:
    """``loads(text)`` for a JSON text that obeys the rules of every motoprofile document.

    Before parsing, its nesting is checked (at most :data:`MAX_JSON_DEPTH` objects
    and arrays deep), so no parser or check recurses deeper; after, that each key
    appears once per object (parsers keep the last of a repeated key, silently: a
    document checked by one reading, e.g. authorised by its ``vehicle_id``, must be
    the document stored). Raises :class:`SchemaError` saying which rule is broken;
    ``loads``'s own errors (not JSON, not UTF-8) pass through unchanged.
    """
    depth, keys = json_text_shape(text)
    if depth > MAX_JSON_DEPTH:
        raise SchemaError(f"the JSON is nested {depth} levels deep; at most {MAX_JSON_DEPTH} "
                          "levels of objects and arrays are read")
    doc = loads(text)
    if json_key_count(doc) != keys:
        twice = ", ".join(repr(_short(k)) for k in _duplicate_keys(text)[:5])
        raise SchemaError(f"the JSON gives a key twice in one object ({twice}): every key "
                          "may appear once, so that no reader takes another value than the "
                          "one checked")
    return doc


def _short(x: Any, n: int = 40) -> str:
    """``x`` as text of at most ``n`` characters, for messages."""
    text = str(x)
    return text if len(text) <= n else text[:n] + "..."


def _problem_text(head: str, problems: list[str]) -> str:
    shown = problems[:_MAX_LISTED]
    more = len(problems) - len(shown)
    tail = f"; ... and {more} more problem(s)" if more else ""
    return f"{head}: " + "; ".join(shown) + tail


# -- validation ------------------------------------------------------------------


def _num(x: Any) -> bool:
    try:
        return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)
    except OverflowError:  # an int beyond any double (json reads 1e400 as inf, 10**400 not)
        return False


def _count(x: Any) -> bool:
    return isinstance(x, int) and not isinstance(x, bool) and x >= 0


def _plain_json_problem(x: Any) -> str | None:
    """Why ``x`` is not plain JSON nested at most :data:`MAX_JSON_DEPTH` deep, or None.

    Iterative, so a document built in Python (not read through :func:`loads_checked`)
    cannot make it recurse either.
    """
    stack = [(x, 0)]
    while stack:
        v, depth = stack.pop()
        if isinstance(v, dict | list | tuple):
            if depth + 1 > MAX_JSON_DEPTH:
                return f"nested deeper than {MAX_JSON_DEPTH} levels"
            if isinstance(v, dict):
                if not all(isinstance(k, str) for k in v):
                    return "has keys that are not strings"
                stack.extend((c, depth + 1) for c in v.values())
            else:
                stack.extend((c, depth + 1) for c in v)
        elif not (v is None or isinstance(v, str | bool) or _num(v)):
            return ("must be plain JSON (str, finite number, bool, null, list, object), "
                    f"holds {_short(repr(v))}")
    return None


def _ident(x: Any) -> bool:
    return isinstance(x, str) and 0 < len(x) <= 200


def vehicle_id_problem(vehicle_id: Any) -> str | None:
    """Why ``vehicle_id`` cannot name a customer, or ``None`` if it can.

    The one rule for pseudonymous vehicle ids, applied where an id is given
    (``onboard classify/run --vehicle-id``) and where a log is posted (the
    fleet): a string of 1 to 200 characters, no control characters, no
    ``/`` and not ``.`` or ``..``, because the fleet addresses a customer
    by ``/v1/customers/{vehicle_id}`` and no URL can name those (an escaped
    ``%2F`` is decoded before routing; ``.`` and ``..`` are path segments).
    """
    if not _ident(vehicle_id):
        return "must be a non-empty string of at most 200 characters"
    if any(ord(c) < 32 or ord(c) == 127 for c in vehicle_id):
        return "must not contain control characters (NUL, newline, tab, ...)"
    if "/" in vehicle_id:
        return (f"{vehicle_id!r} contains '/': the fleet addresses customers by vehicle_id "
                "in URLs; choose a pseudonym without '/'")
    if vehicle_id in (".", ".."):
        return f"{vehicle_id!r} is a path segment no URL can name; choose another pseudonym"
    return None


def validate_classified_log(d: Any) -> list[str]:
    """Every problem of a classified-log JSON document (empty list: valid).

    Checks the schema version; the presence and type of every top-level key and
    that there is no other; per-second records (exactly their keys, types, one
    second each: t_s at least 1 s apart and within duration_s; class A..H or
    null, reason null exactly when classified); curves (fields, ranges, time
    order); histogram shapes 8 x 12 and 12 x 12 with non-negative counts; that
    the histograms, ``unclassified_seconds`` and the records agree; that the
    records' distances do not exceed ``distance_m``; the physical bounds of the
    module docstring.
    """
    if not isinstance(d, Mapping):
        return [f"the document must be a JSON object, got {type(d).__name__}"]
    schema = d.get("schema")
    if schema != SCHEMA:
        if isinstance(schema, str) and schema.startswith(_SCHEMA_NAME + "/"):
            return [
                f"schema {schema!r} is not supported: this motoprofile ({__version__}) reads "
                f"{SCHEMA!r}; upgrade motoprofile to read this log"
            ]
        return [f"schema is {_short(repr(schema))}: not a motoprofile classified log "
                f"(expected {SCHEMA!r})"]
    problems: list[str] = [f"{k}: missing" for k in _TOP_KEYS if k not in d]
    add = problems.append
    unknown = [k for k in d if k not in _TOP_ALLOWED]
    if unknown:
        add(f"{', '.join(repr(_short(k)) for k in unknown[:5])}: unknown key(s); a classified "
            f"log has only {', '.join(['schema', *_TOP_KEYS, 'gps'])} (unknown keys are "
            "refused, not dropped: check the spelling and the schema version)")
    for key in ("log_id", "software"):
        if key in d and not _ident(d[key]):
            add(f"{key}: must be a non-empty string of at most 200 characters")
    if "vehicle_id" in d and (why := vehicle_id_problem(d["vehicle_id"])):
        add(f"vehicle_id: {why}")
    if "start_time" in d and not (isinstance(d["start_time"], str) and _parse_utc(d["start_time"])):
        add(f"start_time: must be an ISO 8601 time in UTC (e.g. 2024-05-01T10:00:00Z), got "
            f"{_short(repr(d['start_time']))}")
    for key in ("duration_s", "distance_m"):
        if key in d and not (_num(d[key]) and d[key] >= 0):
            add(f"{key}: must be a finite number >= 0, got {_short(repr(d[key]))}")
    duration = d["duration_s"] if _num(d.get("duration_s")) and d["duration_s"] >= 0 else None
    if duration is not None and duration > MAX_DURATION_S:
        add(f"duration_s: {duration} s is longer than a log may be ({MAX_DURATION_S:.0f} s, a "
            "week); split the ride into logs")
    if duration is not None and _num(d.get("distance_m")) and (
            d["distance_m"] > MAX_SPEED_MPS * duration + _TOL_M):
        add(f"distance_m: {d['distance_m']} m in {duration} s is faster than "
            f"{MAX_SPEED_MPS:g} m/s on average, more than a motorcycle does")
    vm = d.get("vehicle_model")
    if "vehicle_model" in d:
        if not isinstance(vm, Mapping):
            add("vehicle_model: must be an object with 'name' and 'fingerprint'")
        else:
            if not _ident(vm.get("name")):
                add("vehicle_model.name: must be a non-empty string")
            if not (isinstance(vm.get("fingerprint"), str) and _HEX64_RE.match(vm["fingerprint"])):
                add("vehicle_model.fingerprint: must be a sha256 hex digest (64 lowercase hex)")
    if "classifier" in d and not isinstance(d["classifier"], Mapping):
        add("classifier: must be an object of the classifier settings")
    if d.get("gps") is not None and not isinstance(d["gps"], Mapping):
        add("gps: must be an object or absent")
    for key in ("vehicle_model", "classifier", "gps"):
        if isinstance(d.get(key), Mapping):
            why = _plain_json_problem(d[key])
            if why is not None:
                add(f"{key}: {why}")
            elif key != "gps" and len(json.dumps(d[key])) > MAX_FREE_FORM_BYTES:
                add(f"{key}: more than {MAX_FREE_FORM_BYTES} bytes of JSON; it describes the "
                    "model or the settings, not data")
    _validate_counts(d, duration, add)
    cols = _validate_seconds(d.get("seconds"), duration, add) if "seconds" in d else None
    if cols is not None:
        _validate_certainty(d["seconds"], cols, add)
    if "curves" in d:
        _validate_curves(d["curves"], duration, d.get("distance_m"), add)
    hists_ok = False
    if "histograms" in d:
        h = d["histograms"]
        if not isinstance(h, Mapping):
            add("histograms: must be an object with 'vertical' and 'lateral'")
        else:
            n_before = len(problems)
            for kind in h:
                if kind not in _HISTOGRAM_ALLOWED:
                    add(f"histograms: unknown key {_short(repr(kind))} (only 'vertical', "
                        "'lateral' and 'longitudinal')")
            for kind, allowed in _HISTOGRAM_ALLOWED.items():
                if kind not in h:
                    if kind not in _OPTIONAL_HISTOGRAMS:
                        add(f"histograms.{kind}: missing")
                    continue
                problems.extend(validate_histogram_json(h[kind], kind, f"histograms.{kind}"))
                if isinstance(h[kind], Mapping) and (extra := [k for k in h[kind]
                                                               if k not in allowed]):
                    add(f"histograms.{kind}: unknown key(s) "
                        f"{', '.join(repr(_short(k)) for k in extra[:5])}")
            hists_ok = len(problems) == n_before
    if cols is not None:
        if isinstance(d.get("unclassified_seconds"), Mapping):
            tally = cols.unclassified
            if dict(d["unclassified_seconds"]) != tally:
                add(f"unclassified_seconds: {_short(dict(d['unclassified_seconds']), 200)} does "
                    f"not match the per-second records, which give {tally}")
        if _num(d.get("distance_m")):
            total = math.fsum(cols.distance_m)
            if total > d["distance_m"] * (1 + 1e-6) + 1e-6:
                add(f"distance_m: {d['distance_m']} is less than the {total} m of the "
                    "per-second records")
        if hists_ok:
            _check_histograms_match(d["histograms"], cols, add)
        if (isinstance(d.get("histograms"), Mapping) and "longitudinal" not in d["histograms"]
                and np.isfinite(cols.accel_lon_mps2).any()):
            add(f"histograms.longitudinal: missing, but seconds carry {_ACCEL_KEY}: a log "
                "with accelerations carries their histogram")
    return problems


def log_notes(log: ClassifiedLog | Mapping[str, Any]) -> list[str]:
    """What a valid log lacks that a log of this version has, one sentence each (empty
    for a log of this version). Today: the longitudinal histogram, which logs written
    before motoprofile measured it do not have."""
    if isinstance(log, ClassifiedLog):
        has = log.histograms.longitudinal is not None
    else:
        h = log.get("histograms")
        has = isinstance(h, Mapping) and "longitudinal" in h
    if has:
        return []
    return ["longitudinal: no histogram in this log (written before motoprofile measured "
            "longitudinal acceleration): its seconds are unmeasured in longitudinal "
            "rankings, not zero damage"]


def _validate_counts(d: Mapping[str, Any], duration: float | None, add: Any) -> None:
    """``rejected_frames`` and ``unclassified_seconds``: reason -> count, within bounds."""
    for key in ("rejected_frames", "unclassified_seconds"):
        m = d.get(key)
        if key not in d:
            continue
        if not (isinstance(m, Mapping)
                and all(isinstance(k, str) and 0 < len(k) <= 100 and k.isprintable()
                        and _count(v) for k, v in m.items())):
            add(f"{key}: must be an object of reason (1 to 100 printable characters) -> "
                "non-negative whole count")
        elif len(m) > MAX_REASONS:
            add(f"{key}: {len(m)} reasons; at most {MAX_REASONS}")
        elif key == "rejected_frames" and duration is not None:
            most = MAX_FRAMES_PER_S * max(1.0, duration)
            if any(v > most for v in m.values()):
                add(f"rejected_frames: a count above {most:.0f}, more frames than "
                    f"{MAX_FRAMES_PER_S} a second over the log's {duration} s")


_NUMBER_TYPES = frozenset({int, float})
_NUMBER_OR_NONE = _NUMBER_TYPES | {type(None)}
_RECORD_KEYS = tuple(map(operator.itemgetter,
                         ("t_s", "distance_m", "speed_mps", "class", "reason")))
_CURVATURE_KEY = operator.itemgetter("curvature_1pm")
_CLASS_INDEX: dict[str | None, int] = {None: -1, **{c: i for i, c in enumerate(ROAD_CLASSES)}}


@dataclass(frozen=True)
class _Columns:
    """The per-second records column by column, extracted once for every check."""

    t_s: np.ndarray
    distance_m: np.ndarray
    speed_mps: np.ndarray  # NaN where null
    class_index: np.ndarray  # -1 where null
    curvature_1pm: np.ndarray  # NaN where null
    unclassified: dict[str, int]  # reason -> seconds
    accel_lon_mps2: np.ndarray = field(default_factory=lambda: np.zeros(0))  # NaN: null/absent


def _floats(col: tuple[Any, ...]) -> np.ndarray:
    """Numbers or None (types already checked) as float64 with NaN for None."""
    if None not in col:
        return np.array(col, dtype=float)
    return np.array([math.nan if x is None else x for x in col], dtype=float)


def _ranges_ok(t_s: np.ndarray, distance_m: np.ndarray, speed_mps: np.ndarray,
               curvature_1pm: np.ndarray, duration_s: float | None,
               accel_lon_mps2: np.ndarray | None = None) -> bool:
    """The range checks both extractors share, on the columns (NaN where null): finite
    start times from 0, at least 1 s apart, the last second ending within
    ``duration_s``; finite distances in 0 .. MAX_SPEED_MPS x 1 s; speeds in 0 ..
    MAX_SPEED_MPS and curvatures in 0 .. MAX_CURVATURE_1PM (not infinite);
    accelerations within +-MAX_ACCEL_LON_MPS2."""
    if accel_lon_mps2 is not None and accel_lon_mps2.size and (
            np.isinf(accel_lon_mps2).any()
            or (np.abs(np.nan_to_num(accel_lon_mps2)) > MAX_ACCEL_LON_MPS2).any()):
        return False
    if not (np.all(np.isfinite(t_s)) and t_s[0] >= 0
            and np.all(np.diff(t_s) >= 1.0 - _TOL_S)):
        return False
    if duration_s is not None and t_s[-1] + 1.0 > duration_s + _TOL_S:
        return False
    if not (np.all(np.isfinite(distance_m)) and np.all(distance_m >= 0)
            and np.all(distance_m <= MAX_SPEED_MPS + _TOL_M)):
        return False
    for col, most in ((speed_mps, MAX_SPEED_MPS), (curvature_1pm, MAX_CURVATURE_1PM)):
        if np.isinf(col).any() or (col < 0).any() or (col > most).any():
            return False
    return True


def _columns(recs: list[Any], duration: float | None) -> _Columns | None:
    """The records as columns when every record is valid, else None (no messages).

    The common case of a one-hour log (3,600 records) costs about 2 ms this way, and
    0.3 ms through the compiled one-pass extractor when it is built
    (:func:`_columns_compiled`); only when they say no does the record-by-record check
    below run, to say exactly what is wrong.
    """
    if not recs:
        empty = np.zeros(0)
        return _Columns(empty, empty, empty, np.zeros(0, dtype=int), empty, {}, empty)
    if _records is not None and type(recs) is list:
        compiled = _columns_compiled(recs, duration)
        if compiled is not None:
            return compiled
        # no: the Python path below is the specification, and says no too (tested);
        # it also reads mappings other than dict
    try:  # column by column: a third of the time of transposing rows
        t, dist, speed, klass, why = (tuple(map(key, recs)) for key in _RECORD_KEYS)
        try:  # curvature_1pm is optional, but every log motoprofile writes has it
            curv = tuple(map(_CURVATURE_KEY, recs))
            keys_expected = 6 * len(recs)
        except KeyError:
            curv = tuple(r.get("curvature_1pm") for r in recs)
            keys_expected = 5 * len(recs) + sum(map(operator.contains, recs,
                                                    itertools.repeat("curvature_1pm")))
        for key in _CERTAINTY_KEYS:  # optional, checked by _validate_certainty
            keys_expected += sum(map(operator.contains, recs, itertools.repeat(key)))
        n_accel = sum(map(operator.contains, recs, itertools.repeat(_ACCEL_KEY)))
        keys_expected += n_accel
        accel = tuple(r.get(_ACCEL_KEY) for r in recs) if n_accel else (None,) * len(recs)
        if sum(map(len, recs)) != keys_expected:  # a key of no record
            return None
    except (TypeError, KeyError, AttributeError):
        return None
    if not (set(map(type, t)) <= _NUMBER_TYPES and set(map(type, dist)) <= _NUMBER_TYPES
            and set(map(type, speed)) <= _NUMBER_OR_NONE
            and set(map(type, curv)) <= _NUMBER_OR_NONE
            and set(map(type, accel)) <= _NUMBER_OR_NONE):
        return None
    kinds = set(klass)
    if not kinds <= _CLASS_INDEX.keys():
        return None
    try:
        ta, da = np.array(t, dtype=float), np.array(dist, dtype=float)
        sa, ca, aa = _floats(speed), _floats(curv), _floats(accel)
    except OverflowError:  # an int beyond any double
        return None
    if not _ranges_ok(ta, da, sa, ca, duration, aa):
        return None
    for col, xs in ((speed, sa), (curv, ca), (accel, aa)):
        # NaN only where the record says null: a NaN number is as invalid as inf
        if int(np.count_nonzero(np.isnan(xs))) != col.count(None):
            return None
    index = np.fromiter(map(_CLASS_INDEX.__getitem__, klass), dtype=int, count=len(klass))
    # a reason exactly where there is no class
    no_reason = np.fromiter(map(operator.is_, why, itertools.repeat(None)), dtype=bool,
                            count=len(why))
    if not np.array_equal(no_reason, index >= 0):
        return None
    unclassified: Counter[str] = Counter()
    if None in kinds:
        unclassified.update(why[i] for i in np.flatnonzero(index < 0).tolist())
        if any(not (isinstance(w, str) and _REASON_RE.match(w)) for w in unclassified):
            return None
    return _Columns(ta, da, sa, index, ca, dict(unclassified), aa)


def _columns_compiled(recs: list[Any], duration: float | None) -> _Columns | None:
    """:func:`_columns` with the one-pass C extractor (:mod:`onboard._records`); the
    range checks are the same numpy ones (:func:`_ranges_ok`)."""
    n = len(recs)
    ta, da, sa, ca, aa = (np.empty(n) for _ in range(5))
    index = np.empty(n, dtype=np.int64)
    unclassified = _records.extract(recs, ta, da, sa, ca, aa, index)
    if unclassified is None:
        return None
    if not _ranges_ok(ta, da, sa, ca, duration, aa):
        return None
    if any(not _REASON_RE.match(w) for w in unclassified):
        return None
    return _Columns(ta, da, sa, index, ca, unclassified, aa)


def _record_problems(i: int, r: Any, prev_t: float, duration: float | None) -> list[str]:
    """Every problem of record ``i`` (``prev_t``: the previous record's valid t_s)."""
    p = f"seconds[{i}]"
    if not isinstance(r, Mapping):
        return [f"{p}: must be an object"]
    missing = [k for k in ("t_s", "distance_m", "speed_mps", "class", "reason") if k not in r]
    if missing:
        return [f"{p}: missing {missing}"]
    bad: list[str] = []
    extra = [k for k in r if k not in _RECORD_ALLOWED]
    if extra:
        bad.append(f"{p}: unknown key(s) {', '.join(repr(_short(k)) for k in extra[:5])} "
                   f"(a record has {', '.join(sorted(_RECORD_ALLOWED))})")
    t = r["t_s"]
    if not (_num(t) and t >= 0):
        bad.append(f"{p}.t_s: must be a finite number >= 0, got {_short(repr(t))}")
    else:
        if t <= prev_t:
            bad.append(f"{p}.t_s: {t} does not increase (previous {prev_t})")
        elif t - prev_t < 1.0 - _TOL_S:
            bad.append(f"{p}.t_s: {t} starts {t - prev_t:g} s after the previous second "
                       f"({prev_t}); each record is one second, so they are 1 s apart or more")
        if duration is not None and t + 1.0 > duration + _TOL_S:
            bad.append(f"{p}.t_s: the second [{t}, {t + 1}) ends after duration_s {duration}")
    dist = r["distance_m"]
    if not (_num(dist) and dist >= 0):
        bad.append(f"{p}.distance_m: must be a finite number >= 0, got {_short(repr(dist))}")
    elif dist > MAX_SPEED_MPS + _TOL_M:
        bad.append(f"{p}.distance_m: {dist} m in one second is faster than {MAX_SPEED_MPS:g} "
                   "m/s, more than a motorcycle does")
    for key, most, unit in (("speed_mps", MAX_SPEED_MPS, "m/s"),
                            ("curvature_1pm", MAX_CURVATURE_1PM, "1/m")):
        x = r.get(key)
        if x is not None and not (_num(x) and x >= 0):
            bad.append(f"{p}.{key}: must be a finite number >= 0 or null, got "
                       f"{_short(repr(x))}")
        elif x is not None and x > most:
            bad.append(f"{p}.{key}: {x} {unit} is above {most:g} {unit}, more than a "
                       "motorcycle does")
    a = r.get(_ACCEL_KEY)
    if a is not None and not _num(a):
        bad.append(f"{p}.{_ACCEL_KEY}: must be a finite number or null, got "
                   f"{_short(repr(a))}")
    elif a is not None and abs(a) > MAX_ACCEL_LON_MPS2:
        bad.append(f"{p}.{_ACCEL_KEY}: {a} m/s^2 is beyond +-{MAX_ACCEL_LON_MPS2:g} m/s^2 "
                   "(2 g), more than a motorcycle brakes or accelerates")
    k, why = r["class"], r["reason"]
    if k is not None and k not in ROAD_CLASSES:
        bad.append(f"{p}.class: must be one of {list(ROAD_CLASSES)} or null, got "
                   f"{_short(repr(k))}")
    if k is not None and why is not None:
        bad.append(f"{p}.reason: must be null for a classified second, got {_short(repr(why))}")
    if k is None and not (isinstance(why, str) and _REASON_RE.match(why)):
        bad.append(
            f"{p}.reason: an unclassified second needs a short lower-case reason such as "
            f"'standstill' or 'gap', got {_short(repr(why))}"
        )
    return bad


def _validate_seconds(recs: Any, duration: float | None, add: Any) -> _Columns | None:
    """The records' columns if they are valid, else None with every problem added."""
    if not isinstance(recs, list):
        add("seconds: must be a list of per-second records")
        return None
    cols = _columns(recs, duration)
    if cols is not None:
        return cols
    bad: list[str] = []
    prev_t = -math.inf
    for i, r in enumerate(recs):
        bad += _record_problems(i, r, prev_t, duration)
        if isinstance(r, Mapping) and _num(r.get("t_s")) and r["t_s"] >= 0:
            prev_t = r["t_s"]
    for msg in bad:
        add(msg)
    if bad:
        return None
    cols = _columns(recs, duration)
    if cols is None:  # pragma: no cover - the record-by-record check is the stricter one
        add("seconds: invalid records")
    return cols


def _validate_certainty(recs: list[Any], cols: _Columns, add: Any) -> None:
    """The optional ``gd_n0_m3`` (> 0) and ``class_margin_dec`` (>= 0): finite numbers
    on classified seconds, absent or null on the others."""
    for key in _CERTAINTY_KEYS:
        if not any(map(operator.contains, recs, itertools.repeat(key))):
            continue  # an older log, or one without them: nothing to check (fast)
        values = [r.get(key) for r in recs]
        for i, x in enumerate(values):
            if x is None:
                continue
            if not (_num(x) and (x > 0 if key == "gd_n0_m3" else x >= 0)):
                add(f"seconds[{i}].{key}: must be a finite number "
                    f"{'> 0' if key == 'gd_n0_m3' else '>= 0'} or null, got {x!r}")
            elif cols.class_index[i] < 0:
                add(f"seconds[{i}].{key}: must be null for a second without a class")


def _validate_curves(curves: Any, duration: float | None, distance_m: Any, add: Any) -> None:
    if not isinstance(curves, list):
        add("curves: must be a list")
        return
    if duration is not None and len(curves) > max(1.0, duration):
        add(f"curves: {len(curves)} curves in {duration} s; a motorcycle rides at most one "
            "curve a second")
        return
    prev_end = -math.inf
    allowed = frozenset(_CURVE_FIELDS)
    for i, c in enumerate(curves):
        p = f"curves[{i}]"
        if not isinstance(c, Mapping):
            add(f"{p}: must be an object")
            continue
        missing = [k for k in _CURVE_FIELDS if k not in c]
        if missing:
            add(f"{p}: missing {missing}")
            continue
        extra = [k for k in c if k not in allowed]
        if extra:
            add(f"{p}: unknown key(s) {', '.join(repr(_short(k)) for k in extra[:5])}")
        nums = [k for k in _CURVE_FIELDS if k != "direction"]
        bad = [k for k in nums if not (_num(c[k]) and c[k] >= 0)]
        if bad:
            add(f"{p}: {bad} must be finite numbers >= 0")
            continue
        if c["direction"] not in ("left", "right"):
            add(f"{p}.direction: must be 'left' or 'right', got {_short(repr(c['direction']))}")
        if not c["start_t_s"] < c["end_t_s"]:
            add(f"{p}: end_t_s {c['end_t_s']} must be after start_t_s {c['start_t_s']}")
        if duration is not None and c["end_t_s"] > duration + _TOL_S:
            add(f"{p}.end_t_s: {c['end_t_s']} is after duration_s {duration}")
        if c["start_t_s"] < prev_end - _TOL_S:
            add(f"{p}: starts at {c['start_t_s']} before the previous curve ends ({prev_end})")
        prev_end = c["end_t_s"]
        if c["mean_curvature_1pm"] > c["max_curvature_1pm"] * (1 + 1e-9):
            add(f"{p}: mean_curvature_1pm exceeds max_curvature_1pm")
        if c["max_curvature_1pm"] > MAX_CURVATURE_1PM:
            add(f"{p}.max_curvature_1pm: {c['max_curvature_1pm']} 1/m is above "
                f"{MAX_CURVATURE_1PM:g} 1/m, a tighter turn than a motorcycle rides")
        if c["mean_speed_mps"] > MAX_SPEED_MPS:
            add(f"{p}.mean_speed_mps: {c['mean_speed_mps']} m/s is above {MAX_SPEED_MPS:g} m/s")
        if c["length_m"] > MAX_SPEED_MPS * max(0.0, c["end_t_s"] - c["start_t_s"]) + _TOL_M:
            add(f"{p}.length_m: {c['length_m']} m in {c['end_t_s'] - c['start_t_s']:g} s is "
                f"faster than {MAX_SPEED_MPS:g} m/s")
        if _num(distance_m) and c["start_distance_m"] > distance_m + _TOL_M:
            add(f"{p}.start_distance_m: {c['start_distance_m']} m is beyond the log's "
                f"distance_m {distance_m}")
        if not c["max_lean_rad"] < math.pi / 2:
            add(f"{p}.max_lean_rad: must be below pi/2 (radians), got {c['max_lean_rad']}")


def _check_histograms_match(h: Mapping[str, Any], cols: _Columns, add: Any) -> None:
    expected = _histograms(cols.speed_mps, cols.distance_m, cols.class_index,
                           cols.curvature_1pm,
                           cols.accel_lon_mps2 if "longitudinal" in h else None)
    for kind in ("vertical", "lateral", "longitudinal"):
        if kind not in h:
            continue
        want = getattr(expected, kind)
        if want is None:  # pragma: no cover - built above exactly when the log has it
            continue
        got = h[kind]
        counts = np.asarray(got["counts"], dtype=float)
        if not np.array_equal(counts, want.counts_array()):
            cells = np.argwhere(counts != want.counts_array())
            i, j = (int(x) for x in cells[0])
            add(
                f"histograms.{kind}.counts: {len(cells)} cell(s) disagree with the per-second "
                f"records, first [{i}][{j}]: {int(counts[i, j])} s vs {want.counts_s[i][j]} s"
            )
        dist = np.asarray(got["distance_m"], dtype=float)
        if not np.allclose(dist, want.distance_array(), rtol=1e-9, atol=1e-6):
            add(f"histograms.{kind}.distance_m: disagrees with the per-second records' distances")
        if got["above_top_speed_s"] != want.above_top_speed_s:
            add(
                f"histograms.{kind}.above_top_speed_s: {got['above_top_speed_s']} but the "
                f"per-second records give {want.above_top_speed_s}"
            )


# -- summary ---------------------------------------------------------------------


def _hms(seconds: float) -> str:
    s = round(seconds)
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"


def summarise(log: ClassifiedLog) -> str:
    """A short human summary: distance, duration, time share per class, curves,
    unclassified seconds by reason, rejected frames."""
    n = len(log.seconds)
    lines = [
        f"classified log {log.log_id} (vehicle {log.vehicle_id}), "
        f"start {format_utc(log.start_time)}",
        f"  {log.distance_m / 1000:.2f} km in {_hms(log.duration_s)} ({log.duration_s:.0f} s), "
        f"{n} per-second records; vehicle model {log.vehicle_model.name}",
    ]
    per_class = Counter(r.road_class for r in log.seconds if r.road_class is not None)
    if per_class:
        shares = ", ".join(
            f"{k} {100.0 * per_class[k] / n:.1f} %" for k in ROAD_CLASSES if per_class[k]
        )
        lines.append(f"  road classes (share of all seconds): {shares}")
    else:
        lines.append("  road classes: no classified seconds")
    unclassified = log.unclassified_seconds
    if unclassified:
        text = ", ".join(f"{k} {v} s" for k, v in sorted(unclassified.items()))
        lines.append(f"  unclassified: {sum(unclassified.values())} s ({text})")
    else:
        lines.append("  unclassified: none")
    if log.curves:
        left = sum(c.direction == "left" for c in log.curves)
        tightest = max(c.max_curvature_1pm for c in log.curves)
        length = sum(c.length_m for c in log.curves)
        lines.append(
            f"  curves: {len(log.curves)} ({left} left, {len(log.curves) - left} right), "
            f"{length / 1000:.2f} km in curves, tightest radius {1.0 / tightest:.0f} m"
        )
    else:
        lines.append("  curves: none")
    lat = log.histograms.lateral
    if lat.invalid_cell_s:
        lines.append(f"  lateral seconds above 1 g cells: {lat.invalid_cell_s} s")
    lon = log.histograms.longitudinal
    if lon is None:
        lines.extend(f"  {note}" for note in log_notes(log))
    else:
        counts = lon.counts_array()
        braking, accelerating = int(counts[:5].sum()), int(counts[6:].sum())
        hard = int(counts[:3].sum())
        lines.append(f"  longitudinal: {braking} s braking, {accelerating} s accelerating "
                     f"(0.1 g or more; {hard} s braking at 0.5 g or more)")
    if log.rejected_frames:
        text = ", ".join(f"{k} {v}" for k, v in sorted(log.rejected_frames.items()))
        lines.append(f"  rejected frames: {text}")
    return "\n".join(lines)

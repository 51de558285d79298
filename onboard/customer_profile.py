"""A customer's profile, schema ``motoprofile.customer-profile/1``.

What the fleet service returns for ``GET /v1/customers/{vehicle_id}/profile``
and what ``replay track --profile`` reads: every classified log of one
vehicle joined in time order into one stream of per-second records and
curves, plus the summed histograms. It lives in :mod:`onboard` because both
:mod:`fleet` (which writes it) and :mod:`replay` (which reads it) may import
only :mod:`onboard`.

Document::

    {"schema": "motoprofile.customer-profile/1",
     "vehicle_id": "...",
     "start_time": "2026-05-01T08:30:00Z",        # start of the first log
     "logs": [{"log_id", "start_time", "duration_s", "distance_m",
               "t_offset_s", "distance_offset_m", "seconds"}],
     "seconds": [{"t_s", "distance_m", "speed_mps", "class", "reason",
                  "curvature_1pm"}],
     "curves": [{the Curve fields}],
     "histograms": {"vertical": {...}, "lateral": {...}},
     "totals": {"logs", "seconds", "duration_s", "distance_m"}}

Time and distance run on across logs: a record's ``t_s`` is its log's
``t_offset_s`` (the log's riding time before it, pauses between logs left
out) plus its time in the log, and a curve's ``start_distance_m`` is its
log's ``distance_offset_m`` plus its distance in the log. So replay can lay
the whole profile out as one continuous track. ``logs[i].seconds`` says how
many consecutive records belong to log ``i``.

Imports the standard library and :mod:`onboard` modules below it.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace
from datetime import datetime
from pathlib import Path
from typing import Any

from onboard.classified_log import (
    ClassifiedLog,
    LogHistograms,
    SecondRecord,
    curve_from_json,
    curve_to_json,
    format_utc,
    second_from_json,
    second_to_json,
)
from onboard.curves import Curve
from onboard.errors import InputError, SchemaError
from onboard.fileio import FileErrors, read_json
from onboard.histograms import HistogramTable, validate_histogram_json

__all__ = [
    "SCHEMA",
    "CustomerProfile",
    "LogSummary",
    "from_json_dict",
    "profile_from_logs",
    "read_customer_profile",
    "to_json_dict",
    "write_customer_profile",
]

SCHEMA = "motoprofile.customer-profile/1"
_SCHEMA_NAME = SCHEMA.rsplit("/", 1)[0]


@dataclass(frozen=True)
class LogSummary:
    """One log inside a profile: where its records and distance start."""

    log_id: str
    start_time: datetime
    duration_s: float
    distance_m: float
    t_offset_s: float
    distance_offset_m: float
    seconds: int


@dataclass(frozen=True)
class CustomerProfile:
    """All logs of one vehicle as one continuous stream."""

    vehicle_id: str
    logs: tuple[LogSummary, ...]
    seconds: tuple[SecondRecord, ...]
    curves: tuple[Curve, ...]
    histograms: LogHistograms

    @property
    def start_time(self) -> datetime | None:
        """Start of the first log (None for an empty profile)."""
        return self.logs[0].start_time if self.logs else None

    @property
    def duration_s(self) -> float:
        """Riding time of all logs in s."""
        return float(sum(x.duration_s for x in self.logs))

    @property
    def distance_m(self) -> float:
        """Distance of all logs in m."""
        return float(sum(x.distance_m for x in self.logs))


def profile_from_logs(vehicle_id: str, logs: Iterable[ClassifiedLog]) -> CustomerProfile:
    """Join a vehicle's classified logs in order of start time (ties by log_id)."""
    ordered = sorted(logs, key=lambda g: (g.start_time, g.log_id))
    others = {g.vehicle_id for g in ordered} - {vehicle_id}
    if others:
        raise InputError(f"logs of other vehicles {sorted(others)} in the profile of {vehicle_id}")
    summaries, seconds, curves = [], [], []
    t_off = d_off = 0.0
    for g in ordered:
        summaries.append(LogSummary(g.log_id, g.start_time, g.duration_s, g.distance_m,
                                    t_off, d_off, len(g.seconds)))
        seconds += [replace(r, t_s=r.t_s + t_off) for r in g.seconds]
        curves += [replace(c, start_t_s=c.start_t_s + t_off, end_t_s=c.end_t_s + t_off,
                           start_distance_m=c.start_distance_m + d_off) for c in g.curves]
        t_off += g.duration_s
        d_off += g.distance_m
    hist = LogHistograms(
        vertical=HistogramTable.total((g.histograms.vertical for g in ordered), "vertical"),
        lateral=HistogramTable.total((g.histograms.lateral for g in ordered), "lateral"),
    )
    return CustomerProfile(vehicle_id, tuple(summaries), tuple(seconds), tuple(curves), hist)


def to_json_dict(profile: CustomerProfile) -> dict[str, Any]:
    """The JSON document of a profile."""
    return {
        "schema": SCHEMA,
        "vehicle_id": profile.vehicle_id,
        "start_time": format_utc(profile.start_time) if profile.start_time else None,
        "logs": [{"log_id": x.log_id, "start_time": format_utc(x.start_time),
                  "duration_s": x.duration_s, "distance_m": x.distance_m,
                  "t_offset_s": x.t_offset_s, "distance_offset_m": x.distance_offset_m,
                  "seconds": x.seconds} for x in profile.logs],
        "seconds": [second_to_json(r) for r in profile.seconds],
        "curves": [curve_to_json(c) for c in profile.curves],
        "histograms": {"vertical": profile.histograms.vertical.to_json(),
                       "lateral": profile.histograms.lateral.to_json()},
        "totals": {"logs": len(profile.logs), "seconds": len(profile.seconds),
                   "duration_s": profile.duration_s, "distance_m": profile.distance_m},
    }


def _problems(d: Any) -> list[str]:
    if not isinstance(d, Mapping):
        return ["the document is not a JSON object"]
    schema = d.get("schema")
    if not isinstance(schema, str) or not schema.startswith(_SCHEMA_NAME + "/"):
        return [f"schema is {schema!r}, expected {SCHEMA!r}"]
    if schema != SCHEMA:
        return [f"unknown schema version {schema!r}; this motoprofile reads {SCHEMA!r}: "
                "upgrade motoprofile to read it"]
    out = []
    for key, expected in (("vehicle_id", str), ("logs", list), ("seconds", list),
                          ("curves", list), ("histograms", Mapping)):
        if not isinstance(d.get(key), expected):
            out.append(f"{key}: missing or not a {expected.__name__}")
    if out:
        return out
    for kind in ("vertical", "lateral"):
        out += validate_histogram_json(d["histograms"].get(kind), kind, f"histograms.{kind}")
    n = sum(int(x.get("seconds", 0)) for x in d["logs"] if isinstance(x, Mapping))
    if n != len(d["seconds"]):
        out.append(f"logs list {n} seconds, the profile has {len(d['seconds'])}")
    t: list[float] = [r["t_s"] for r in d["seconds"] if isinstance(r, Mapping)
                      and isinstance(r.get("t_s"), int | float)]
    if len(t) != len(d["seconds"]):
        out.append("seconds: every record needs a numeric t_s")
    elif any(b < a for a, b in itertools.pairwise(t)):
        out.append("seconds: t_s must not decrease")
    return out


def from_json_dict(d: Any) -> CustomerProfile:
    """A profile from its JSON document; :class:`SchemaError` says what is wrong."""
    problems = _problems(d)
    if problems:
        raise SchemaError("invalid customer profile: " + "; ".join(problems[:20]))
    try:
        logs = tuple(LogSummary(x["log_id"], datetime.fromisoformat(
            x["start_time"].replace("Z", "+00:00")), float(x["duration_s"]),
            float(x["distance_m"]), float(x["t_offset_s"]), float(x["distance_offset_m"]),
            int(x["seconds"])) for x in d["logs"])
        return CustomerProfile(
            vehicle_id=d["vehicle_id"], logs=logs,
            seconds=tuple(second_from_json(r) for r in d["seconds"]),
            curves=tuple(curve_from_json(c) for c in d["curves"]),
            histograms=LogHistograms(
                vertical=HistogramTable.from_json(d["histograms"]["vertical"], "vertical"),
                lateral=HistogramTable.from_json(d["histograms"]["lateral"], "lateral")))
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise SchemaError(f"invalid customer profile: {exc!r}") from None


def write_customer_profile(path: str | Path, profile: CustomerProfile) -> None:
    """Write a profile as JSON."""
    Path(path).write_text(json.dumps(to_json_dict(profile), allow_nan=False), encoding="utf-8")


def read_customer_profile(path: str | Path) -> CustomerProfile:
    """Read a profile; a missing, truncated or foreign file gives a clear error."""
    return from_json_dict(read_json(path, _PROFILE_FILE))


#: A missing file is an input error, bytes that are no JSON document a schema error.
_PROFILE_FILE = FileErrors(InputError, invalid=SchemaError, invalid_message="not a JSON document",
                           invalid_hint="truncated?", undecodable_is_invalid=True)

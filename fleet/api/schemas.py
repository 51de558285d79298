"""Pydantic models of the HTTP boundary: ``...Create`` in, ``...Public`` out.

Strict (no coercion from strings) and closed (unknown keys are errors)
where they take input. The classified log is not a pydantic model: a
one-hour log has 3,600 records and :func:`onboard.classified_log.validate_classified_log`
is the source of truth, so :data:`CLASSIFIED_LOG_SCHEMA` only documents its
shape in the OpenAPI document.

Imports pydantic, the standard library, :mod:`onboard` (the classified-log bounds, the
example) and :data:`fleet.services.matrices.MAX_MATRIX_VALUE`.
"""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from fleet.services.matrices import MAX_MATRIX_VALUE
from onboard.classified_log import (
    MAX_CURVATURE_1PM,
    MAX_DURATION_S,
    MAX_FREE_FORM_BYTES,
    MAX_JSON_DEPTH,
    MAX_REASONS,
    MAX_SPEED_MPS,
)
from onboard.damage_matrix import TABLE_4_6_FZ_FRONT

__all__ = [
    "CLASSIFIED_LOG_SCHEMA",
    "CustomerDetailPublic",
    "CustomerListPublic",
    "CustomerPublic",
    "DamageMatrixCreate",
    "DamageMatrixListPublic",
    "DamageMatrixPublic",
    "DesignRelevantPublic",
    "ErasedPublic",
    "ErrorPublic",
    "HealthPublic",
    "HistogramPublic",
    "LogAcceptedPublic",
    "ProfilePublic",
    "RankedPublic",
    "RankingPublic",
    "TokenCreate",
    "TokenCreatedPublic",
    "TokenPublic",
]


class _In(BaseModel):
    model_config = ConfigDict(strict=True, extra="forbid")


class ErrorPublic(BaseModel):
    """Every error answer: a code, what went wrong and what to do, and any problems."""

    error: str = Field(examples=["invalid_document"])
    message: str
    problems: list[str] = []


class LogAcceptedPublic(BaseModel):
    log_id: str
    vehicle_id: str
    status: Literal["created", "unchanged"]


class ErasedPublic(BaseModel):
    """What a DELETE removed: the vehicle's logs ``log_ids``, and the logs it has left."""

    vehicle_id: str
    deleted_logs: int
    log_ids: list[str]
    logs_left: int


_NUM = {"type": "number"}
_NONNEG = {"type": "number", "minimum": 0}
_COUNT = {"type": "integer", "minimum": 0}
_SECOND = {
    "type": "object",
    "description": "one second of riding; records start at least 1 s apart",
    "required": ["t_s", "distance_m", "speed_mps", "class", "reason"],
    "additionalProperties": False,
    "properties": {
        "t_s": {**_NONNEG, "description": "start of the second, s from the log's start"},
        "distance_m": {**_NONNEG, "maximum": MAX_SPEED_MPS,
                       "description": "travelled in the second (at most 120 m/s x 1 s)"},
        "speed_mps": {"type": ["number", "null"], "minimum": 0, "maximum": MAX_SPEED_MPS},
        "class": {"type": ["string", "null"], "enum": [*"ABCDEFGH", None]},
        "reason": {"type": ["string", "null"], "pattern": "^[a-z][a-z0-9_-]{0,39}$"},
        "curvature_1pm": {"type": ["number", "null"], "minimum": 0,
                          "maximum": MAX_CURVATURE_1PM},
        "gd_n0_m3": {"type": ["number", "null"], "exclusiveMinimum": 0,
                     "description": "the class's G_d(n0) estimate, m^3 (classified seconds)"},
        "class_margin_dec": {"type": ["number", "null"], "minimum": 0,
                             "description": "margin to the nearer class boundary, decades"},
    },
}
_CURVE = {
    "type": "object",
    "required": ["start_t_s", "end_t_s", "start_distance_m", "length_m", "mean_curvature_1pm",
                 "max_curvature_1pm", "direction", "mean_speed_mps", "max_lean_rad"],
    "additionalProperties": False,
    "properties": {
        "start_t_s": _NONNEG, "end_t_s": _NONNEG, "start_distance_m": _NONNEG,
        "length_m": {**_NONNEG, "description": "at most 120 m/s x the curve's duration"},
        "mean_curvature_1pm": {**_NONNEG, "maximum": MAX_CURVATURE_1PM},
        "max_curvature_1pm": {**_NONNEG, "maximum": MAX_CURVATURE_1PM},
        "direction": {"type": "string", "enum": ["left", "right"]},
        "mean_speed_mps": {**_NONNEG, "maximum": MAX_SPEED_MPS},
        "max_lean_rad": {**_NONNEG, "exclusiveMaximum": 1.5707963267948966},
    },
}
_HIST = {
    "type": "object",
    "required": ["rows", "speed_bins_mps", "counts", "distance_m", "above_top_speed_s"],
    "additionalProperties": False,
    "properties": {
        "rows": {"type": "array"}, "speed_bins_mps": {"type": "array", "items": _NUM},
        "counts": {"type": "array", "items": {"type": "array", "items": _COUNT}},
        "distance_m": {"type": "array", "items": {"type": "array", "items": _NONNEG}},
        "above_top_speed_s": _COUNT, "invalid_cell_s": _COUNT,
    },
}
_REASON_COUNTS = {"type": "object", "maxProperties": MAX_REASONS,
                  "propertyNames": {"minLength": 1, "maxLength": 100},
                  "additionalProperties": _COUNT}
CLASSIFIED_LOG_SCHEMA: dict[str, Any] = {
    "title": "ClassifiedLog",
    "description": (
        "A classified log, schema motoprofile.classified-log/1 (see onboard.classified_log "
        "for every rule; the service checks them all). Closed: keys not named here are "
        "refused, not dropped (vehicle_model beyond name and fingerprint, classifier and "
        f"gps are free objects of plain JSON; the first two at most {MAX_FREE_FORM_BYTES} "
        f"bytes). Nested at most {MAX_JSON_DEPTH} levels, every key once per object. "
        "Physical bounds: speeds up to 120 m/s, per-second distances up to 120 m, the log's "
        "distance up to 120 m/s x duration_s, duration_s up to a week, per-second records at "
        "least 1 s apart and inside duration_s, curvatures up to 10 1/m, at most one curve "
        "a second, rejected_frames counts up to 100,000 a second."),
    "type": "object",
    "required": ["schema", "log_id", "vehicle_id", "start_time", "duration_s", "distance_m",
                 "vehicle_model", "software", "classifier", "seconds", "curves", "histograms",
                 "rejected_frames", "unclassified_seconds"],
    "additionalProperties": False,
    "properties": {
        "schema": {"type": "string", "enum": ["motoprofile.classified-log/1"]},
        "log_id": {"type": "string", "minLength": 1, "maxLength": 200},
        "vehicle_id": {"type": "string", "minLength": 1, "maxLength": 200,
                       "description": "a pseudonym: no '/', no control characters, "
                                      "not '.' or '..'"},
        "start_time": {"type": "string", "format": "date-time"},
        "duration_s": {**_NONNEG, "maximum": MAX_DURATION_S},
        "distance_m": _NONNEG,
        "vehicle_model": {"type": "object", "required": ["name", "fingerprint"]},
        "software": {"type": "string", "minLength": 1, "maxLength": 200},
        "classifier": {"type": "object"},
        "seconds": {"type": "array", "items": _SECOND},
        "curves": {"type": "array", "items": _CURVE},
        "histograms": {"type": "object", "required": ["vertical", "lateral"],
                       "additionalProperties": False,
                       "properties": {"vertical": _HIST, "lateral": _HIST,
                                      "longitudinal": {
                                          **_HIST, "description": "absent in logs written "
                                          "before motoprofile measured longitudinal "
                                          "acceleration (issue 20)"}}},
        "rejected_frames": _REASON_COUNTS,
        "unclassified_seconds": _REASON_COUNTS,
        "gps": {"type": "object"},
    },
}


_TABLE_4_6: dict[str, Any] = {
    "schema": "motoprofile.damage-matrix/1", "load": "fz_front_n", "kind": "vertical",
    "rows": list("ABCDEFGH"), "speed_bins_mps": list(range(5, 65, 5)),
    "values": [list(row) for row in TABLE_4_6_FZ_FRONT],
    "statistic": "median", "source": "thesis Table 4.6 (F_Z,ft, normalised to B at 10 m/s)",
}


class DamageMatrixCreate(_In):
    """A damage matrix, schema motoprofile.damage-matrix/1 (see onboard.damage_matrix)."""

    schema_: Literal["motoprofile.damage-matrix/1"] = Field(alias="schema")
    load: str = Field(examples=["fz_front_n"])
    kind: Literal["vertical", "lateral", "longitudinal"]
    rows: list[str] | list[float]
    speed_bins_mps: list[float]
    values: list[list[Annotated[float, Field(ge=0, le=MAX_MATRIX_VALUE)] | None]] = Field(
        description=f"d_ij per row and speed bin, 0 .. {MAX_MATRIX_VALUE:g}; null where the "
                    "load is not service load")
    statistic: Literal["median", "min", "max"] = Field(
        description="the statistic of the per-second damages in a cell (thesis Table 4.7); "
                    "each statistic of a load is a series of its own")
    source: str

    model_config = ConfigDict(strict=True, extra="forbid", populate_by_name=True,
                              json_schema_extra={"examples": [_TABLE_4_6]})

    def document(self) -> dict[str, Any]:
        """The JSON document (with ``schema``, not ``schema_``)."""
        return self.model_dump(by_alias=True)


class DamageMatrixPublic(BaseModel):
    load: str
    statistic: Literal["median", "min", "max"] = Field(
        description="the series' statistic of the per-second damages (thesis Table 4.7)")
    kind: Literal["vertical", "lateral", "longitudinal"]
    version: int = Field(description="counts within the series (load, statistic)")
    created_at: datetime
    matrix: dict[str, Any] = Field(description="the motoprofile.damage-matrix/1 document")


class DamageMatrixListPublic(BaseModel):
    matrices: list[DamageMatrixPublic]


class HistogramPublic(BaseModel):
    rows: list[str] | list[float]
    speed_bins_mps: list[int]
    counts: list[list[int]] = Field(description="seconds per cell, rows x speed bins")
    distance_m: list[list[float]]
    above_top_speed_s: int
    invalid_cell_s: int | None = None


class CustomerPublic(BaseModel):
    vehicle_id: str
    logs: int
    records: int = Field(description="per-second records of all logs")
    duration_s: float | None = Field(
        description="null only if the stored total is not a finite number (logs stored by "
                    "an earlier version without physical bounds)")
    distance_m: float | None = Field(description="null as duration_s")
    first_start_time: datetime | None
    last_start_time: datetime | None


class CustomerListPublic(BaseModel):
    customers: list[CustomerPublic]
    next_after: str | None = Field(
        description="pass as ?after= for the next page; null on the last page")


class CustomerDetailPublic(CustomerPublic):
    histograms: dict[str, HistogramPublic] = Field(
        description="vertical, lateral and longitudinal: seconds and distance per cell")
    unmeasured_longitudinal_s: int = Field(
        default=0, description="riding seconds of the customer's logs without a longitudinal "
                               "histogram (written before motoprofile measured it)")


class ProfilePublic(BaseModel):
    """The motoprofile.customer-profile/1 document (see onboard.customer_profile)."""

    schema_: Literal["motoprofile.customer-profile/1"] = Field(alias="schema")
    vehicle_id: str
    start_time: str | None
    logs: list[dict[str, Any]]
    seconds: list[dict[str, Any]]
    curves: list[dict[str, Any]]
    histograms: dict[str, HistogramPublic]
    totals: dict[str, float]


class RankedPublic(BaseModel):
    vehicle_id: str
    damage_score: float | None = Field(
        description="d_tot; null if it is not a finite number (then `problem` says why; "
                    "such a score ranks above every finite one)")
    rank: int = Field(description="1 = the most damaging")
    uncovered_seconds: int = Field(
        description="seconds in cells without a damage score (special/misuse region; for a "
                    "longitudinal matrix also the riding seconds of logs without a "
                    "longitudinal histogram)")
    distance_m: float | None = Field(description="null if the stored total is not finite")
    problem: str | None = Field(
        default=None, description="present only when a value above is null: what is wrong")


class DesignRelevantPublic(BaseModel):
    vehicle_id: str
    damage_score: float | None = Field(description="null if not a finite number")
    rank: int


class _RankingFields(BaseModel):
    load: str
    kind: Literal["vertical", "lateral", "longitudinal"]
    matrix_version: int
    statistic: str
    percentile: float
    per_1000_km: bool
    customer_count: int
    uncovered_seconds: int
    customers: list[RankedPublic]
    design_relevant: DesignRelevantPublic | None


class RankingOnePublic(_RankingFields):
    """The ranking of one load."""


class RankingPublic(_RankingFields):
    """The first requested load at the top level, every load in ``rankings``.

    The shape of docs/architecture.md §5.2.
    """

    rankings: list[RankingOnePublic]


class TokenCreate(_In):
    scope: Literal["vehicle", "analyst", "admin"]
    vehicle_id: str | None = Field(default=None, min_length=1, max_length=200,
                                   pattern=r"^[^\x00]*$")
    label: str = Field(default="", max_length=200, pattern=r"^[^\x00]*$")


class TokenPublic(BaseModel):
    id: int
    scope: str
    vehicle_id: str | None
    label: str
    created_at: datetime
    revoked_at: datetime | None


class TokenCreatedPublic(TokenPublic):
    token: str = Field(description="shown once; the service keeps only its hash")


class HealthPublic(BaseModel):
    status: Literal["ok", "degraded"]
    database: str
    schema_revision: str | None
    expected_revision: str
    writable: bool | None = Field(
        None, description="whether a write committed (checked at most every "
                          "MOTOPROFILE_HEALTH_PROBE_S per worker); null if not checked")
    free_bytes: int | None = Field(
        None, description="SQLite: bytes the database may still grow by; null on PostgreSQL")

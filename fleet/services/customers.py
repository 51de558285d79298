"""Customers: their totals, summed histograms and the profile replay reads.

Stored data that today's rules would refuse (logs an earlier version accepted:
unknown keys, durations of 1.7e308 s whose sum overflows) never makes an answer
fail for everyone: the API reports a non-finite total as ``null``, and the
profile of a customer with such a log is a :class:`fleet.errors.StoredDataInvalid`
(409) naming the log to erase.

Imports the standard library, :mod:`fleet` modules below services and
:mod:`onboard` (histograms, classified log, customer profile).
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime
from typing import Any

from fleet import cells
from fleet.db.engine import Database
from fleet.db.models import CustomerRow
from fleet.errors import NotFound, StoredDataInvalid
from fleet.repositories import customers as repo
from fleet.repositories import logs as log_repo
from fleet.services.ingest import decode_document
from fleet.services.times import as_utc
from onboard.classified_log import LogHistograms, from_json_dict
from onboard.customer_profile import profile_from_logs, to_json_dict
from onboard.errors import SchemaError
from onboard.histograms import HistogramTable, rows_of

__all__ = ["CustomerSummary", "StoredLog", "customer_detail", "customer_logs", "customer_profile",
           "list_customers"]

_N_SPEED = 12


@dataclass(frozen=True)
class CustomerSummary:
    """A customer's totals: logs, per-second records, riding time (s), distance (m)
    (infinite only if logs stored by an earlier version overflow them)."""

    vehicle_id: str
    logs: int
    records: int
    duration_s: float
    distance_m: float
    first_start_time: datetime | None
    last_start_time: datetime | None


@dataclass(frozen=True)
class StoredLog:
    """One stored log of a customer, without its records: when it started and was
    received (UTC), its length (s, m) and per-second records."""

    log_id: str
    start_time: datetime
    duration_s: float
    distance_m: float
    records: int
    received_at: datetime



def _summary(row: CustomerRow) -> CustomerSummary:
    return CustomerSummary(row.vehicle_id, row.logs, row.records, row.duration_s,
                           row.distance_m, as_utc(row.first_start_time),
                           as_utc(row.last_start_time))


def histograms_of(row: CustomerRow) -> LogHistograms:
    """The customer's summed histograms from its stored cells."""
    n, d = cells.decode(row.cells)

    def table(kind: str, above: int) -> HistogramTable:
        n_rows = len(rows_of(kind))
        sl = slice(cells.offset_of(kind), cells.offset_of(kind) + n_rows * _N_SPEED)
        return HistogramTable(kind, tuple(map(tuple, n[sl].reshape(n_rows, _N_SPEED).tolist())),
                              tuple(map(tuple, d[sl].reshape(n_rows, _N_SPEED).tolist())),
                              above)

    return LogHistograms(
        vertical=table("vertical", row.vertical_above_top_speed_s),
        lateral=table("lateral", row.lateral_above_top_speed_s),
        longitudinal=table("longitudinal", row.longitudinal_above_top_speed_s))


def unmeasured_longitudinal_s(row: CustomerRow) -> int:
    """Riding seconds of the customer's logs that have no longitudinal histogram."""
    n, _ = cells.decode(row.cells)
    return int(n[cells.UNMEASURED_LONGITUDINAL_CELL])


def list_customers(db: Database, limit: int = 100,
                   after: str | None = None) -> list[CustomerSummary]:
    """Customers with at least one log, by vehicle_id, ``limit`` after ``after``."""
    with db.session() as s:
        return [_summary(r) for r in repo.list_page(s, limit, after)]


def _row(s: Any, vehicle_id: str) -> CustomerRow:
    row = repo.by_vehicle(s, vehicle_id)
    if row is None or row.logs == 0:
        raise NotFound(f"no customer {vehicle_id!r}: no log of this vehicle is stored")
    return row


def customer_detail(db: Database, vehicle_id: str
                    ) -> tuple[CustomerSummary, LogHistograms, int]:
    """Totals, summed histograms and unmeasured longitudinal seconds of one customer."""
    with db.session() as s:
        row = _row(s, vehicle_id)
        return _summary(row), histograms_of(row), unmeasured_longitudinal_s(row)


def customer_profile(db: Database, vehicle_id: str) -> dict[str, Any]:
    """The ``motoprofile.customer-profile/1`` document of a customer (all logs in time order)."""
    with db.session() as s:
        row = _row(s, vehicle_id)
        blobs = log_repo.documents_of_customer(s, row.id)
    logs = []
    for blob in blobs:
        doc = decode_document(blob)
        try:
            logs.append(from_json_dict(doc))
        except SchemaError as exc:
            raise StoredDataInvalid(
                f"log {doc.get('log_id')!r} of {vehicle_id!r} was stored by an earlier version "
                f"and is not a valid classified log today ({str(exc)[:300]}); erase it, then "
                "ask again") from None
    # logs valid today sum to finite totals (a week per log at most)
    return to_json_dict(profile_from_logs(vehicle_id, logs))


def customer_logs(db: Database, vehicle_id: str) -> list[StoredLog]:
    """The customer's stored logs, oldest start first (no documents are read)."""
    with db.session() as s:
        row = _row(s, vehicle_id)
        listed = log_repo.listing_of_customer(s, row.id)
    return [StoredLog(r.log_id, as_utc(r.start_time) or r.start_time, r.duration_s, r.distance_m,
                      r.records, as_utc(r.received_at) or r.received_at) for r in listed]

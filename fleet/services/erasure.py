"""Erasure: remove a classified log or a whole customer, keeping every aggregate exact.

Customer data falls under data-protection law, and a poisoned upload must be
removable. :func:`delete_log` removes one log; :func:`delete_customer` every
log of a vehicle and the vehicle itself.

**Exact aggregates.** A customer's totals and histograms are sums over its
logs, and the distances are floating-point sums: subtracting a log would
leave rounding residue, so the customer's aggregate is *recomputed* from its
remaining logs, added in the order the logs were stored (row id order, which
is the order ingest added them: a log row is inserted while the customer row
is locked). The result is bit for bit the aggregate of a database in which
the deleted log was never posted; seconds, record and log counts are integers
anyway. The logs are read and summed before the write lock is taken (a
customer with a thousand hour-long logs takes seconds to decode); the write
then checks that the customer's ``change_seq`` has not moved meanwhile, and
sums again under the lock if it has.

**Every worker.** The erasure takes a ``change_seq`` like an upload, so the
ranking cache of every worker process reads the customer again at its next
ranking and drops a customer without logs (:mod:`fleet.services.ranking`):
no worker answers with scores of erased data.

**The erased customer** (and one whose last log was deleted). Its logs are
deleted and its row is emptied: totals zero, no histograms, and its
vehicle_id replaced by ``/erased/<row id>``, a name no vehicle can have
(vehicle ids contain no ``/``), so no pseudonym is kept. The row stays
because row ids must never come back (SQLite reuses the highest rowid) while
a ranking cache may still hold one. API tokens bound to the vehicle are not
touched: revoke them (``fleet token revoke``) if the vehicle must stop
posting; a log it posts later makes a new customer.

**Posting again.** A deleted log's ``log_id`` is free again: posting the log
later stores it as a new upload (201) and counts it again, like any log.

Imports the standard library, numpy, :mod:`fleet` modules below services and
:mod:`onboard.classified_log` (the vehicle-id rule).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

import numpy as np

from fleet import cells
from fleet.db.engine import Database
from fleet.errors import NotFound
from fleet.repositories import customers as customer_repo
from fleet.repositories import logs as log_repo
from fleet.services.ingest import above_top_speed_s, decode_document, log_cells
from fleet.services.times import as_utc
from onboard.classified_log import vehicle_id_problem

__all__ = ["ERASED_PREFIX", "Erased", "aggregate_of", "delete_customer", "delete_log"]

ERASED_PREFIX = "/erased/"
"""The vehicle_id of an erased customer's row is this and its row id (no vehicle id has '/')."""

_OPTIMISTIC_TRIES = 3


@dataclass(frozen=True)
class Erased:
    """What an erasure removed: the vehicle's logs ``log_ids`` and how many it has left."""

    vehicle_id: str
    log_ids: tuple[str, ...]
    logs_left: int



def aggregate_of(logs: Sequence[Any]) -> dict[str, Any]:
    """The aggregate columns of a customer whose logs are ``logs`` (rows of
    :func:`fleet.repositories.logs.summaries_of_customer`), added in the given order with
    the same arithmetic as :func:`fleet.services.ingest.ingest_log`."""
    agg = dict(customer_repo.EMPTY_AGGREGATE)
    n = np.zeros(cells.N_CELLS, dtype=np.int64)
    d = np.zeros(cells.N_CELLS, dtype=np.float64)
    for row in logs:
        doc = decode_document(row.document)
        n_log, d_log = log_cells(doc)
        n, d = n + n_log, d + d_log
        start = as_utc(row.start_time)
        first, last = agg["first_start_time"], agg["last_start_time"]
        agg.update({
            "logs": agg["logs"] + 1,
            "records": agg["records"] + row.records,
            "duration_s": agg["duration_s"] + row.duration_s,
            "distance_m": agg["distance_m"] + row.distance_m,
            "first_start_time": start if first is None else min(first, start),
            "last_start_time": start if last is None else max(last, start),
            **{key: agg[key] + x for key, x in above_top_speed_s(doc).items()},
        })
    agg["cells"] = cells.encode(n, d) if logs else b""
    return agg


def delete_log(db: Database, log_id: str) -> Erased:
    """Delete the stored log ``log_id`` and recompute its customer's aggregate (a customer
    left without logs is emptied as by :func:`delete_customer`); :class:`NotFound` if no
    such log is stored."""
    for attempt in range(_OPTIMISTIC_TRIES + 1):
        with db.session() as s:  # read and sum outside the write lock
            found = log_repo.locate(s, log_id)
            if found is None:
                raise NotFound(f"no log {log_id!r} is stored")
            seq = customer_repo.change_seq_of(s, found.customer_id)  # before the logs
            summed = aggregate_of(log_repo.summaries_of_customer(s, found.customer_id,
                                                                 without=found.id))
        under_lock = attempt == _OPTIMISTIC_TRIES
        with db.write_session() as s:
            customer = customer_repo.lock_by_id(s, found.customer_id)
            if under_lock:
                summed = aggregate_of(log_repo.summaries_of_customer(s, found.customer_id,
                                                                     without=found.id))
            elif customer is None or customer.change_seq != seq:
                continue  # a log of this customer came or went meanwhile: sum again
            if customer is None or not log_repo.delete(s, found.id):
                raise NotFound(f"no log {log_id!r} is stored")
            values = {**summed, "updated_at": datetime.now(UTC)}
            if summed["logs"] == 0:  # no customer any more: keep no pseudonym
                values["vehicle_id"] = f"{ERASED_PREFIX}{customer.id}"
            values["change_seq"] = customer_repo.next_change_seq(s)  # last: see ingest
            customer_repo.save_aggregate(s, customer.id, values)
            return Erased(customer.vehicle_id, (log_id,), summed["logs"])
    raise RuntimeError("unreachable: the last try sums under the lock")  # pragma: no cover


def delete_customer(db: Database, vehicle_id: str) -> Erased:
    """Delete every log of ``vehicle_id`` and empty its customer row (see the module
    docstring); :class:`NotFound` if the service has no row of this vehicle."""
    if vehicle_id_problem(vehicle_id) is not None:  # e.g. an erased row's /erased/<id>
        raise NotFound(f"no customer {vehicle_id!r}: no log of this vehicle is stored")
    with db.write_session() as s:
        row = customer_repo.by_vehicle(s, vehicle_id)
        customer = None if row is None else customer_repo.lock_by_id(s, row.id)
        if customer is None or customer.vehicle_id != vehicle_id:
            raise NotFound(f"no customer {vehicle_id!r}: no log of this vehicle is stored")
        log_ids = log_repo.delete_of_customer(s, customer.id)
        customer_repo.save_aggregate(s, customer.id, {
            **customer_repo.EMPTY_AGGREGATE, "vehicle_id": f"{ERASED_PREFIX}{customer.id}",
            "updated_at": datetime.now(UTC), "change_seq": customer_repo.next_change_seq(s)})
    return Erased(vehicle_id, tuple(log_ids), 0)

"""Classified logs in: validate, authorise, store exactly once, update the customer's totals.

``POST /v1/logs`` is idempotent by ``log_id``: the first post stores the log
(``created``), the same content again changes nothing (``unchanged``), the
same id with other content is a :class:`fleet.errors.LogConflict`. The log
row and the customer's aggregate (counts, distance, time, summed
histograms) are written in one transaction, after the customer row is
locked, so concurrent posts never lose or double an update, and a crash
leaves either both or neither.

"Same content" means the same document: byte-identical bodies are compared
by their sha256; otherwise both documents are compared as parsed JSON. When
the service does not store GPS (the default) the ``gps`` object is dropped
before storing, and is then not part of the comparison either.

A body may come gzip-compressed (``Content-Encoding: gzip``, as the onboard
uploader sends it: a tenth of the mobile data). It is inflated up to the
body size limit (a larger result is refused like a larger body) and, when
nothing is dropped from it, stored as it came, without compressing again.
The sha256 is always that of the JSON text.

Imports the standard library, numpy, SQLAlchemy (for IntegrityError),
:mod:`fleet` modules below services and :mod:`onboard.classified_log`.
"""

from __future__ import annotations

import hashlib
import json
import zlib
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

import numpy as np

from fleet.services.times import as_utc

try:
    import orjson
except ImportError:  # pragma: no cover - orjson is a dependency; json is the fallback
    orjson = None  # type: ignore[assignment]
from sqlalchemy.exc import DBAPIError, IntegrityError

from fleet import cells
from fleet.db.engine import Database
from fleet.errors import InvalidDocument, LogConflict, PayloadTooLarge, TotalsOverflow
from fleet.repositories import customers as customer_repo
from fleet.repositories import logs as log_repo
from fleet.services.auth import Principal
from onboard.classified_log import (
    loads_checked,
    unmeasured_longitudinal,
    validate_classified_log,
)
from onboard.errors import SchemaError
from onboard.histograms import HISTOGRAM_KINDS

__all__ = ["IngestResult", "above_top_speed_s", "decode_document", "inflate_gzip", "ingest_log",
           "log_cells",
           "parse_json_body"]

_RETRIES = 3
_ZLIB_LEVEL = 1  # 3x faster than the default for 15 % more bytes; ingest is CPU-bound


@dataclass(frozen=True)
class IngestResult:
    """What happened to a posted log: ``created`` True (stored now) or False (already stored)."""

    log_id: str
    vehicle_id: str
    created: bool


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not valid JSON")


def _loads(body: bytes) -> Any:
    if orjson is not None:
        return orjson.loads(body)
    return json.loads(body.decode("utf-8"), parse_constant=_reject_constant)


def parse_json_body(body: bytes) -> Any:
    """A request body as JSON; :class:`InvalidDocument` if it is not UTF-8 JSON, is
    nested more than :data:`onboard.classified_log.MAX_JSON_DEPTH` deep (checked before
    parsing) or gives a key twice in one object (see
    :func:`onboard.classified_log.loads_checked`).

    Parsed with orjson (five times the standard library's speed on a one-hour
    log; it rejects NaN, Infinity and numbers that overflow a double, as the
    classified-log schema does) when it is installed, else with :mod:`json`.
    """
    try:
        return loads_checked(body, _loads)
    except SchemaError as exc:
        raise InvalidDocument(f"the body is not a JSON document motoprofile reads: {exc}"
                              ) from None
    except UnicodeDecodeError:
        raise InvalidDocument("the body is not UTF-8 text; send a JSON document") from None
    except json.JSONDecodeError as exc:
        if "UTF-8" in exc.msg:
            raise InvalidDocument("the body is not UTF-8 text; send a JSON document") from None
        raise InvalidDocument(f"the body is not valid JSON ({exc.msg} at line {exc.lineno} "
                              f"column {exc.colno})") from None
    except (ValueError, RecursionError) as exc:
        raise InvalidDocument(f"the body is not valid JSON ({exc})") from None


def inflate_gzip(body: bytes, max_bytes: int) -> bytes:
    """A gzip request body inflated; :class:`PayloadTooLarge` above ``max_bytes``
    inflated, :class:`InvalidDocument` if it is not gzip data."""
    d = zlib.decompressobj(wbits=16 + zlib.MAX_WBITS)
    try:
        out = d.decompress(body, max_bytes + 1)
    except zlib.error as exc:
        raise InvalidDocument(f"the body is not gzip data ({exc}); send the JSON "
                              "uncompressed or gzip it whole") from None
    if len(out) > max_bytes:
        raise PayloadTooLarge(f"the body inflates to more than {max_bytes} bytes "
                              "(MOTOPROFILE_UPLOAD_MAX_BYTES); split the log into shorter ones")
    if not d.eof or d.unused_data:
        raise InvalidDocument("the gzip body is truncated or has data after its end; "
                              "send the whole log as one gzip stream")
    return out


def decode_document(stored: bytes) -> Any:
    """A stored log document (zlib- or gzip-compressed JSON) as a JSON dict."""
    raw = zlib.decompress(stored, wbits=32 + zlib.MAX_WBITS)  # either header
    return orjson.loads(raw) if orjson is not None else json.loads(raw)


def log_cells(doc: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """A classified log's histograms as dense per-cell seconds and distances (m), in the
    index space of :mod:`fleet.cells`."""
    h = doc["histograms"]
    n = np.zeros(cells.N_CELLS, dtype=np.int64)
    d = np.zeros(cells.N_CELLS, dtype=np.float64)
    for kind in HISTOGRAM_KINDS:
        if kind in h:  # the longitudinal one is missing in logs of an earlier motoprofile
            counts = np.asarray(h[kind]["counts"], dtype=np.int64).ravel()
            at = cells.offset_of(kind)
            n[at:at + counts.size] = counts
            d[at:at + counts.size] = np.asarray(h[kind]["distance_m"], dtype=np.float64).ravel()
    if "longitudinal" not in h:
        seconds, metres = unmeasured_longitudinal((r["speed_mps"] for r in doc["seconds"]),
                                                  (r["distance_m"] for r in doc["seconds"]))
        n[cells.UNMEASURED_LONGITUDINAL_CELL] = seconds
        d[cells.UNMEASURED_LONGITUDINAL_CELL] = metres
    return n, d


def above_top_speed_s(doc: dict[str, Any]) -> dict[str, int]:
    """The aggregate's ``<kind>_above_top_speed_s`` of one log (0 for a histogram it
    lacks)."""
    h = doc["histograms"]
    return {f"{kind}_above_top_speed_s": int(h[kind]["above_top_speed_s"]) if kind in h else 0
            for kind in HISTOGRAM_KINDS}


def _same(stored: Any, new: dict[str, Any], store_gps: bool) -> bool:
    if not store_gps:
        new = {k: v for k, v in new.items() if k != "gps"}
    return bool(stored == new)


def ingest_log(db: Database, body: bytes, principal: Principal, *,
               store_gps: bool = False, gzipped: bytes | None = None) -> IngestResult:
    """Store a posted classified log once (see the module docstring).

    ``body`` is the JSON text; ``gzipped``, if the request came compressed,
    the gzip stream ``body`` was inflated from (it is then stored as it is).
    Raises :class:`InvalidDocument` (not JSON or not a valid classified
    log, with every problem), :class:`fleet.errors.Forbidden` (the token
    may not post for this vehicle) or :class:`LogConflict`.
    """
    doc = parse_json_body(body)
    problems = validate_classified_log(doc)
    if problems:
        raise InvalidDocument(f"invalid classified log: {len(problems)} problem(s)", problems)
    vehicle_id, log_id = doc["vehicle_id"], doc["log_id"]
    if "\x00" in log_id:
        raise InvalidDocument("log_id must not contain NUL characters")
    principal.require_poster_for(vehicle_id)
    body_sha256 = hashlib.sha256(body).hexdigest()
    if "gps" in doc and not store_gps:
        kept = {k: v for k, v in doc.items() if k != "gps"}
        stored = zlib.compress(json.dumps(kept, allow_nan=False, separators=(",", ":"))
                               .encode(), _ZLIB_LEVEL)
    elif gzipped is not None:
        stored = gzipped
    else:
        stored = zlib.compress(body, _ZLIB_LEVEL)
    n_new, d_new = log_cells(doc)
    above = above_top_speed_s(doc)
    start = datetime.fromisoformat(doc["start_time"].replace("Z", "+00:00")).astimezone(UTC)
    for attempt in range(_RETRIES):
        try:
            with db.write_session() as s:
                customer = customer_repo.lock_or_create(s, vehicle_id)
                now = datetime.now(UTC)
                if not log_repo.insert_new(
                        s, log_id=log_id, customer_id=customer.id, start_time=start,
                        duration_s=float(doc["duration_s"]), distance_m=float(doc["distance_m"]),
                        records=len(doc["seconds"]), curves=len(doc["curves"]),
                        body_sha256=body_sha256, document=stored, received_at=now):
                    existing = log_repo.by_log_id(s, log_id)
                    if existing is None:  # pragma: no cover - a conflict needs a stored row
                        raise IntegrityError("log_id", None, Exception("vanished"))
                    if existing.body_sha256 == body_sha256 or _same(
                            decode_document(existing.document), doc, store_gps):
                        return IngestResult(log_id, vehicle_id, created=False)
                    raise LogConflict(
                        f"log {log_id} is already stored with other content; a log_id "
                        "names one log forever: classify again to get a new id")
                n_old, d_old = cells.decode(customer.cells)
                n_sum = n_old + n_new
                if n_sum.max(initial=0) > cells.MAX_COUNT_S:
                    raise TotalsOverflow(
                        f"log {log_id} would take {vehicle_id!r}'s seconds in a histogram "
                        f"cell beyond {cells.MAX_COUNT_S} s (136 years), more than a "
                        "customer's totals hold; nothing was stored")
                first = customer.first_start_time
                last = customer.last_start_time
                customer_repo.save_aggregate(s, customer.id, {
                    "logs": customer.logs + 1,
                    "records": customer.records + len(doc["seconds"]),
                    "duration_s": customer.duration_s + float(doc["duration_s"]),
                    "distance_m": customer.distance_m + float(doc["distance_m"]),
                    "first_start_time": start if first is None else min(as_utc(first), start),
                    "last_start_time": start if last is None else max(as_utc(last), start),
                    "cells": cells.encode(n_sum, d_old + d_new),
                    **{key: getattr(customer, key) + x for key, x in above.items()},
                    "updated_at": now,
                    # last: holds the counter's lock only for the commit
                    "change_seq": customer_repo.next_change_seq(s),
                })
            return IngestResult(log_id, vehicle_id, created=True)
        except IntegrityError:
            # another worker inserted the same customer between our select and our
            # insert; the next round sees its row
            if attempt == _RETRIES - 1:
                raise
        except DBAPIError as exc:
            # a pooled connection had died (the database restarted): the pool is
            # fresh now and nothing was written; anything else is the caller's 503
            if not exc.connection_invalidated or attempt == _RETRIES - 1:
                raise
    raise RuntimeError("unreachable: the last retry re-raises")  # pragma: no cover


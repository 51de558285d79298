"""Queries of the ``logs`` table."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import Table, bindparam, func, select
from sqlalchemy import insert as sql_insert
from sqlalchemy.orm import Session

from fleet.db.models import LogRow

__all__ = ["by_log_id", "count", "documents_of_customer", "insert"]


_T: Table = LogRow.__table__  # type: ignore[assignment]
# built once (see fleet.repositories.customers)
_BY_LOG_ID = select(_T.c.id, _T.c.body_sha256, _T.c.document).where(
    _T.c.log_id == bindparam("b_log_id"))
_INSERT = sql_insert(_T)


def by_log_id(s: Session, log_id: str) -> Any:
    """The stored log ``log_id``: its ``id``, ``body_sha256`` and ``document``; or None."""
    return s.execute(_BY_LOG_ID, {"b_log_id": log_id}).first()


def insert(s: Session, *, log_id: str, customer_id: int, start_time: datetime,
           duration_s: float, distance_m: float, records: int, curves: int, body_sha256: str,
           document: bytes, received_at: datetime) -> None:
    """Insert one log; a duplicate ``log_id`` raises IntegrityError."""
    s.execute(_INSERT, {"log_id": log_id, "customer_id": customer_id, "start_time": start_time,
                        "duration_s": duration_s, "distance_m": distance_m, "records": records,
                        "curves": curves, "body_sha256": body_sha256, "document": document,
                        "received_at": received_at})


def documents_of_customer(s: Session, customer_id: int) -> list[bytes]:
    """The stored (compressed) documents of a customer, oldest start first."""
    rows = s.execute(select(LogRow.document).where(LogRow.customer_id == customer_id)
                     .order_by(LogRow.start_time, LogRow.log_id))
    return [bytes(r[0]) for r in rows]


def count(s: Session) -> int:
    return int(s.scalar(select(func.count()).select_from(LogRow)) or 0)

"""Queries of the ``logs`` table."""

from __future__ import annotations

from typing import Any

from sqlalchemy import Table, bindparam, func, select
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.orm import Session

from fleet.db.models import LogRow

__all__ = ["by_log_id", "count", "documents_of_customer", "insert_new"]


_T: Table = LogRow.__table__  # type: ignore[assignment]
# built once (see fleet.repositories.customers)
_BY_LOG_ID = select(_T.c.id, _T.c.body_sha256, _T.c.document).where(
    _T.c.log_id == bindparam("b_log_id"))
_INSERT_NEW = {"sqlite": sqlite.insert(_T).on_conflict_do_nothing().returning(_T.c.id),
               "postgresql": postgresql.insert(_T).on_conflict_do_nothing().returning(_T.c.id)}


def by_log_id(s: Session, log_id: str) -> Any:
    """The stored log ``log_id``: its ``id``, ``body_sha256`` and ``document``; or None."""
    return s.execute(_BY_LOG_ID, {"b_log_id": log_id}).first()


def insert_new(s: Session, **values: Any) -> bool:
    """Insert one log unless its ``log_id`` is stored (then nothing changes); whether
    it was inserted. One round trip where checking first and inserting took two."""
    stmt = _INSERT_NEW[s.get_bind().dialect.name]
    return s.execute(stmt, values).first() is not None


def documents_of_customer(s: Session, customer_id: int) -> list[bytes]:
    """The stored (compressed) documents of a customer, oldest start first."""
    rows = s.execute(select(LogRow.document).where(LogRow.customer_id == customer_id)
                     .order_by(LogRow.start_time, LogRow.log_id))
    return [bytes(r[0]) for r in rows]


def count(s: Session) -> int:
    return int(s.scalar(select(func.count()).select_from(LogRow)) or 0)

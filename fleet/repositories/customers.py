"""Queries of the ``customers`` table: the per-vehicle aggregates."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from sqlalchemy import Table, bindparam, func, select, update
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.orm import Session

from fleet.db.models import ChangeCounterRow, CustomerRow

__all__ = ["EMPTY_AGGREGATE", "RankingRows", "by_vehicle", "change_seq_of", "count", "list_page",
           "lock_by_id", "lock_or_create", "next_change_seq", "ranking_rows", "save_aggregate",
           "touch_change_counter"]

_T: Table = CustomerRow.__table__  # type: ignore[assignment]

# The ingest path's statements are built once: SQLAlchemy then only looks up their
# compiled form (statement construction was a third of the database time of a post).
EMPTY_AGGREGATE: dict[str, Any] = {
    "logs": 0, "records": 0, "duration_s": 0.0, "distance_m": 0.0, "cells": b"",
    "first_start_time": None, "last_start_time": None, "vertical_above_top_speed_s": 0,
    "lateral_above_top_speed_s": 0, "longitudinal_above_top_speed_s": 0}
"""The aggregate columns of a customer without logs."""
_NEW_CUSTOMER = {**EMPTY_AGGREGATE, "change_seq": 0}
_CREATE = {"sqlite": sqlite.insert(_T).on_conflict_do_nothing(),
           "postgresql": postgresql.insert(_T).on_conflict_do_nothing()}
_SELECT = select(_T).where(_T.c.vehicle_id == bindparam("b_vehicle_id"))
_SELECT_FOR_UPDATE = _SELECT.with_for_update()
_SAVE = update(_T).where(_T.c.id == bindparam("b_id"))
_C: Table = ChangeCounterRow.__table__  # type: ignore[assignment]
_NEXT_SEQ = update(_C).where(_C.c.id == 1).values(seq=_C.c.seq + 1).returning(_C.c.seq)
_TOUCH_SEQ = update(_C).where(_C.c.id == 1).values(seq=_C.c.seq)


def lock_or_create(s: Session, vehicle_id: str) -> Any:
    """The customer row of ``vehicle_id`` (columns as attributes), created if new,
    locked for this transaction.

    PostgreSQL: ``SELECT ... FOR UPDATE``; SQLite: the writer's ``BEGIN
    IMMEDIATE`` already holds the database's write lock.
    """
    dialect = s.get_bind().dialect.name
    stmt = _SELECT_FOR_UPDATE if dialect == "postgresql" else _SELECT
    row = s.execute(stmt, {"b_vehicle_id": vehicle_id}).first()  # the common case
    if row is None:
        s.execute(_CREATE[dialect], {"vehicle_id": vehicle_id, **_NEW_CUSTOMER})
        row = s.execute(stmt, {"b_vehicle_id": vehicle_id}).one()
    return row


def change_seq_of(s: Session, customer_id: int) -> int | None:
    """The customer's ``change_seq`` (None if there is no such row)."""
    seq = s.scalar(select(_T.c.change_seq).where(_T.c.id == customer_id))
    return None if seq is None else int(seq)


def lock_by_id(s: Session, customer_id: int) -> Any:
    """The customer row ``customer_id`` locked for this transaction (as
    :func:`lock_or_create`), or None."""
    stmt = select(_T).where(_T.c.id == customer_id)
    if s.get_bind().dialect.name == "postgresql":
        stmt = stmt.with_for_update()
    return s.execute(stmt).first()


def save_aggregate(s: Session, customer_id: int, values: dict[str, Any]) -> None:
    """Set the columns named in ``values`` of customer ``customer_id``."""
    s.execute(_SAVE, {"b_id": customer_id, **values})


def by_vehicle(s: Session, vehicle_id: str) -> CustomerRow | None:
    return s.scalars(select(CustomerRow).where(CustomerRow.vehicle_id == vehicle_id)).first()


def count(s: Session) -> int:
    return int(s.scalar(select(func.count()).select_from(CustomerRow)) or 0)


def list_page(s: Session, limit: int, after: str | None) -> list[CustomerRow]:
    """Customers in vehicle_id order, ``limit`` of them after ``after`` (keyset paging)."""
    stmt = select(CustomerRow).where(CustomerRow.logs > 0).order_by(CustomerRow.vehicle_id)
    if after is not None:
        stmt = stmt.where(CustomerRow.vehicle_id > after)
    return list(s.scalars(stmt.limit(limit)))


def touch_change_counter(s: Session) -> None:
    """Write the change counter's row without changing it (the health write probe:
    the row every log insert writes last)."""
    s.execute(_TOUCH_SEQ)


def next_change_seq(s: Session) -> int:
    """Take the next change sequence number; call it last before commit (it locks the
    counter row until then, so numbers are handed out in commit order)."""
    return int(s.execute(_NEXT_SEQ).one()[0])


@dataclass(frozen=True)
class RankingRows:
    """What a ranking reads of customers: row ids, vehicle ids, distances (m),
    stored cells and the largest change_seq among them (-1 if none); ``emptied``:
    customers changed since that now have no log (their logs were deleted or they
    were erased), for a cache to drop."""

    id: list[int]
    vehicle_id: list[str]
    distance_m: list[float]
    cells: list[bytes]
    max_change_seq: int
    emptied: list[int] = field(default_factory=list)


def ranking_rows(s: Session, changed_after: int | None = None) -> RankingRows:
    """Every customer with a log, or every customer with ``change_seq > changed_after``
    (those without a log in ``emptied``).

    Goes through the DBAPI cursor: a million rows as plain tuples are several
    times faster than as ORM rows.
    """
    raw: Any = s.connection().connection.dbapi_connection
    ph = "?" if s.get_bind().dialect.name == "sqlite" else "%s"
    sql = "SELECT id, vehicle_id, distance_m, cells, change_seq, logs FROM customers"
    cur = raw.cursor()
    try:
        if changed_after is None:
            cur.execute(sql + " WHERE logs > 0")
        else:
            cur.execute(sql + f" WHERE change_seq > {ph}", (changed_after,))
        rows = cur.fetchall()
    finally:
        cur.close()
    if not rows:
        return RankingRows([], [], [], [], -1)
    top = int(max(r[4] for r in rows))
    emptied = [int(r[0]) for r in rows if r[5] <= 0]
    rows = [r for r in rows if r[5] > 0]
    if not rows:
        return RankingRows([], [], [], [], top, emptied)
    ids, vids, dist, blobs, _, _ = zip(*rows, strict=True)
    return RankingRows(list(ids), list(vids), list(dist), [bytes(b) for b in blobs], top,
                       emptied)

"""Queries of the ``tokens`` table."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import Connection, Table, bindparam, select, update
from sqlalchemy.orm import Session

from fleet.db.models import TokenRow

__all__ = ["insert", "list_all", "lookup", "revoke"]

_T: Table = TokenRow.__table__  # type: ignore[assignment]
_LOOKUP = select(_T.c.id, _T.c.scope, _T.c.vehicle_id, _T.c.revoked_at).where(
    _T.c.token_sha256 == bindparam("b_sha"))


def insert(s: Session, token_sha256: str, scope: str, vehicle_id: str | None, label: str,
           now: datetime) -> TokenRow:
    row = TokenRow(token_sha256=token_sha256, scope=scope, vehicle_id=vehicle_id, label=label,
                   created_at=now)
    s.add(row)
    s.flush()
    return row


def lookup(conn: Connection, token_sha256: str) -> Any:
    """``id, scope, vehicle_id, revoked_at`` of a token by its hash, or None (one
    prebuilt statement: it runs on every request)."""
    return conn.execute(_LOOKUP, {"b_sha": token_sha256}).first()


def list_all(s: Session) -> list[TokenRow]:
    return list(s.scalars(select(TokenRow).order_by(TokenRow.id)))


def revoke(s: Session, token_id: int, now: datetime) -> bool:
    """Mark a token revoked; False if there is no such (unrevoked) token."""
    res = s.execute(update(TokenRow).where(TokenRow.id == token_id,
                                           TokenRow.revoked_at.is_(None))
                    .values(revoked_at=now))
    return bool(getattr(res, "rowcount", 0))

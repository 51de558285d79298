"""Times as the services hand them on: aware, in UTC.

SQLite hands back naive datetimes (they were stored in UTC); PostgreSQL
aware ones in the session's zone. :func:`as_utc` makes both the same.
"""

from __future__ import annotations

from datetime import UTC, datetime
from typing import overload

__all__ = ["as_utc"]


@overload
def as_utc(t: datetime) -> datetime: ...
@overload
def as_utc(t: None) -> None: ...
def as_utc(t: datetime | None) -> datetime | None:
    """``t`` as an aware UTC datetime (a naive one is taken as UTC); ``None`` stays ``None``."""
    if t is None:
        return None
    return t.replace(tzinfo=UTC) if t.tzinfo is None else t.astimezone(UTC)

"""Can the service store a log right now? The write probe behind ``/v1/health``.

Reading the schema revision, all that health did before, succeeds on a
database that cannot write: with the disk full every upload got 503 while
health said "ok". :func:`check_writable` therefore

- commits a real write: ``UPDATE change_counter SET seq = seq`` in a write
  transaction, the row every log insert writes last (a read-only database or
  file system, a PostgreSQL standby or read-only transaction, a revoked
  permission, an I/O error all fail it), changing nothing;
- on SQLite, measures the room left: the free space of the file system that
  holds the database (its ``-wal`` grows there too) and, if SQLite's
  ``max_page_count`` is lower, the pages left under it. Below
  ``MOTOPROFILE_HEALTH_MIN_FREE_BYTES`` (default 64 MiB, two of the largest
  uploads) the database is reported full: SQLite reuses its WAL and free pages,
  so a one-row write can still succeed when a 400 kB log no longer fits.
  PostgreSQL does not tell a client its free disk space: there only the write
  is checked (watch the server's disk too).

The result is kept per process for ``MOTOPROFILE_HEALTH_PROBE_S`` (default
10 s), so a flood of health requests (they need no token) costs one small
write per worker and interval.

Imports the standard library, SQLAlchemy, :mod:`fleet.db` and
:mod:`fleet.repositories`.
"""

from __future__ import annotations

import os
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from sqlalchemy.exc import DBAPIError

from fleet.db.engine import Database
from fleet.repositories import customers as customer_repo
from fleet.repositories import logs as log_repo

__all__ = ["WriteCheck", "WriteProbe", "check_writable", "room_bytes", "stored_counts"]


@dataclass(frozen=True)
class WriteCheck:
    """The outcome of one probe: whether the write committed, ``problem`` None when a log
    can be stored, ``free_bytes`` the room left on SQLite (None on PostgreSQL)."""

    wrote: bool
    problem: str | None
    free_bytes: int | None

    @property
    def ok(self) -> bool:
        return self.problem is None


def room_bytes(db: Database) -> int | None:
    """Bytes a SQLite database may still grow by (file system and ``max_page_count``);
    None on PostgreSQL."""
    if db.dialect != "sqlite":
        return None
    path = Path(str(db.url.database)).expanduser()
    st = os.statvfs(path.parent)
    free = st.f_bavail * st.f_frsize
    with db.write_engine.connect() as conn:
        page = int(conn.exec_driver_sql("PRAGMA page_size").scalar() or 0)
        count = int(conn.exec_driver_sql("PRAGMA page_count").scalar() or 0)
        limit = int(conn.exec_driver_sql("PRAGMA max_page_count").scalar() or 0)
        unused = int(conn.exec_driver_sql("PRAGMA freelist_count").scalar() or 0)
    return min(free, max(0, limit - count + unused) * page)


def _mib(n: int) -> str:
    return f"{n / 2**20:.1f} MiB"


def check_writable(db: Database, min_free_bytes: int) -> WriteCheck:
    """Probe the database now (see the module docstring)."""
    try:
        with db.write_session() as s:
            customer_repo.touch_change_counter(s)
    except DBAPIError as exc:
        reason = str(getattr(exc, "orig", exc)).strip().splitlines()[0][:200]
        return WriteCheck(False, f"cannot write: {reason}", _safe_room(db))
    except OSError as exc:  # the writers' lock file (SQLite) cannot be opened
        return WriteCheck(False, f"cannot write: {exc.strerror or exc}", None)
    room = _safe_room(db)
    if room is not None and room < min_free_bytes:
        return WriteCheck(True, f"full: {_mib(room)} left for the database, below "
                          f"MOTOPROFILE_HEALTH_MIN_FREE_BYTES ({_mib(min_free_bytes)}); "
                          "free disk space", room)
    return WriteCheck(True, None, room)


def _safe_room(db: Database) -> int | None:
    try:
        return room_bytes(db)
    except (OSError, DBAPIError):
        return None


@dataclass
class WriteProbe:
    """:func:`check_writable` at most once per ``interval_s`` in this process (thread-safe;
    a caller that finds a probe running waits for its result)."""

    interval_s: float
    min_free_bytes: int
    last: WriteCheck | None = None
    runs: int = 0
    _at: float = field(default=-float("inf"))
    _lock: threading.Lock = field(default_factory=threading.Lock)

    @staticmethod
    def of(db: Database, interval_s: float, min_free_bytes: int) -> WriteProbe:
        probe = db.derived.setdefault("health", WriteProbe(interval_s, min_free_bytes))
        if not isinstance(probe, WriteProbe):  # only this module writes the key
            raise TypeError("db.derived['health'] is not a WriteProbe")
        return probe

    def check(self, db: Database) -> WriteCheck:
        with self._lock:
            now = time.monotonic()
            if self.last is None or now - self._at >= self.interval_s:
                self.last = check_writable(db, self.min_free_bytes)
                self._at = time.monotonic()
                self.runs += 1
            return self.last


def stored_counts(db: Database) -> dict[str, int]:
    """Customers and logs stored, for ``/v1/metrics`` (one read session)."""
    with db.session() as s:
        return {"customers": customer_repo.count(s), "logs": log_repo.count(s)}

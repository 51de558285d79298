"""Argument helpers shared by the fleet commands (not a command itself)."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from datetime import UTC, datetime
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from fleet.db.engine import Database
    from fleet.services.auth import TokenInfo
    from fleet.services.customers import CustomerSummary

__all__ = ["add_database_argument", "erase_each", "iso_time", "open_database", "summary_json",
           "token_json"]


def add_database_argument(parser: argparse.ArgumentParser) -> None:
    """``--database URL``."""
    parser.add_argument(
        "--database", metavar="URL",
        help="SQLAlchemy URL of the fleet database: sqlite:///PATH or "
             "postgresql://USER:PASSWORD@HOST/DB (default: $MOTOPROFILE_DATABASE_URL, else "
             "SQLite in the data directory $MOTOPROFILE_DATA_DIR, "
             "~/.local/share/motoprofile)")


def open_database(args: argparse.Namespace, migrate: bool = True) -> Database:
    """The database of ``--database``, migrated to the newest schema unless told not to.

    A server that cannot be reached, a missing driver or a schema newer than this
    motoprofile raise :mod:`fleet.errors` classes with one line that says what to do.
    """
    from alembic.util.exc import CommandError
    from sqlalchemy.exc import DBAPIError

    from fleet.db.engine import Database, database_error, unusable
    from fleet.db.migrate import upgrade
    from fleet.errors import DatabaseUnavailable
    from fleet.settings import Settings

    db = Database(Settings.from_env(database_url=args.database))
    if migrate:
        try:
            upgrade(db)
        except DBAPIError as exc:
            db.dispose()
            if not unusable(exc):
                raise
            raise database_error(db.display_url(), exc) from None
        except CommandError as exc:  # e.g. a revision this version does not know
            db.dispose()
            raise DatabaseUnavailable(
                f"cannot migrate the database {db.display_url()}: {exc}; it was made by a "
                "newer motoprofile: upgrade motoprofile, or name another database") from None
    return db


def iso_time(t: datetime | None) -> str | None:
    """A UTC time as the API writes it (``2026-05-01T08:00:00Z``)."""
    if t is None:
        return None
    return t.astimezone(UTC).isoformat().replace("+00:00", "Z")


def summary_json(c: CustomerSummary) -> dict[str, Any]:
    """A customer as ``GET /v1/customers`` lists it (a total that is not finite is null)."""
    from fleet.api._responses import finite_or_none

    return {"vehicle_id": c.vehicle_id, "logs": c.logs, "records": c.records,
            "duration_s": finite_or_none(c.duration_s),
            "distance_m": finite_or_none(c.distance_m),
            "first_start_time": iso_time(c.first_start_time),
            "last_start_time": iso_time(c.last_start_time)}


def token_json(t: TokenInfo) -> dict[str, Any]:
    """A token as ``GET /v1/tokens`` lists it (never its secret)."""
    return {"id": t.id, "scope": t.scope, "vehicle_id": t.vehicle_id, "label": t.label,
            "created_at": iso_time(t.created_at), "revoked_at": iso_time(t.revoked_at)}


def erase_each(names: list[str], erase: Callable[[str], dict[str, Any]], as_json: bool,
               done: Callable[[dict[str, Any]], str], missing: Callable[[str], str]) -> int:
    """``erase(name)`` for each distinct name (a :class:`fleet.errors.NotFound` counts it
    as not found), then print ``{"deleted": [...], "not_found": [...]}`` or a line each;
    exit status 1 if any was not found, else 0."""
    from fleet.errors import NotFound
    from onboard.outfiles import print_json

    deleted, absent = [], []
    for name in dict.fromkeys(names):
        try:
            deleted.append(erase(name))
        except NotFound:
            absent.append(name)
    if as_json:
        print_json({"deleted": deleted, "not_found": absent})
    else:
        for d in deleted:
            print(done(d))
        for name in absent:
            print(missing(name))
    return 1 if absent else 0

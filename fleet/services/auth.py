"""API tokens and what each scope may do; the per-token rate limiter.

Tokens are 32 random bytes (``secrets.token_urlsafe``) after the prefix
``mpf_``; the database keeps only their sha256. A fast hash is enough here
(unlike for passwords) because a token has 256 bits of entropy: nobody can
guess it offline from its hash. Scopes:

- ``vehicle``: post classified logs for its own ``vehicle_id`` only;
- ``analyst``: read customers, profiles, rankings and matrices;
- ``admin``: all of the above, post logs for any vehicle, put damage
  matrices, create and revoke tokens.

Imports the standard library, :mod:`fleet.db`, :mod:`fleet.repositories`
and :mod:`fleet.errors`.
"""

from __future__ import annotations

import hashlib
import secrets
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

from fleet.db.engine import Database, retry_on_reconnect
from fleet.db.models import TokenRow
from fleet.errors import Forbidden, InvalidDocument, NotAuthenticated, NotFound, RateLimited
from fleet.repositories import tokens as repo
from fleet.services.times import as_utc

__all__ = [
    "SCOPES",
    "TOKEN_PREFIX",
    "NewToken",
    "Principal",
    "RateLimiter",
    "TokenInfo",
    "authenticate",
    "create_token",
    "hash_token",
    "list_tokens",
    "revoke_token",
]

SCOPES = ("vehicle", "analyst", "admin")
TOKEN_PREFIX = "mpf_"


@dataclass(frozen=True)
class Principal:
    """Who is calling: the token's id, scope and (for ``vehicle``) its vehicle."""

    token_id: int
    scope: str
    vehicle_id: str | None

    def require_reader(self) -> None:
        """Analysts and admins may read fleet data."""
        if self.scope not in ("analyst", "admin"):
            raise Forbidden(f"a {self.scope} token cannot read fleet data; use an analyst token")

    def require_admin(self) -> None:
        if self.scope != "admin":
            raise Forbidden(f"a {self.scope} token cannot do this; use an admin token")

    def require_poster_for(self, vehicle_id: str) -> None:
        """Vehicle tokens post for their own vehicle; admins for any."""
        if self.scope == "admin":
            return
        if self.scope != "vehicle":
            raise Forbidden(f"an {self.scope} token cannot post logs; use a vehicle token")
        if self.vehicle_id != vehicle_id:
            raise Forbidden(f"this token posts for vehicle {self.vehicle_id!r}, not for "
                            f"{vehicle_id!r}")


@dataclass(frozen=True)
class TokenInfo:
    """A stored token without its secret."""

    id: int
    scope: str
    vehicle_id: str | None
    label: str
    created_at: datetime
    revoked_at: datetime | None


@dataclass(frozen=True)
class NewToken:
    """A token just created: ``token`` is shown once and never stored."""

    token: str
    info: TokenInfo


def hash_token(token: str) -> str:
    """sha256 hex of a token, as stored."""
    return hashlib.sha256(token.encode("utf-8")).hexdigest()


def _info(row: TokenRow) -> TokenInfo:
    return TokenInfo(row.id, row.scope, row.vehicle_id, row.label,
                     as_utc(row.created_at), as_utc(row.revoked_at) if row.revoked_at else None)



def create_token(db: Database, scope: str, vehicle_id: str | None = None,
                 label: str = "") -> NewToken:
    """A new random token of ``scope``; ``vehicle`` tokens need a ``vehicle_id``."""
    if scope not in SCOPES:
        raise InvalidDocument(f"scope must be one of {list(SCOPES)}, got {scope!r}")
    if scope == "vehicle" and not vehicle_id:
        raise InvalidDocument("a vehicle token needs the vehicle_id it may post for")
    if scope != "vehicle" and vehicle_id:
        raise InvalidDocument("only vehicle tokens are bound to a vehicle_id")
    if vehicle_id is not None and not 0 < len(vehicle_id) <= 200:
        raise InvalidDocument("vehicle_id must have 1 to 200 characters")
    token = TOKEN_PREFIX + secrets.token_urlsafe(32)
    with db.write_session() as s:
        row = repo.insert(s, hash_token(token), scope, vehicle_id, label[:200],
                          datetime.now(UTC))
        return NewToken(token, _info(row))


def authenticate(db: Database, token: str | None) -> Principal:
    """The principal of a bearer token; :class:`NotAuthenticated` if unknown or revoked."""
    if not token:
        raise NotAuthenticated("no token: send 'Authorization: Bearer <token>' (create one "
                               "with 'motoprofile fleet token create')")
    digest = hash_token(token)

    def look() -> Any:
        with db.autocommit() as conn:
            return repo.lookup(conn, digest)

    row = retry_on_reconnect(look)
    if row is None or row.revoked_at is not None:
        raise NotAuthenticated("unknown or revoked token")
    return Principal(row.id, row.scope, row.vehicle_id)


def list_tokens(db: Database) -> list[TokenInfo]:
    with db.session() as s:
        return [_info(r) for r in repo.list_all(s)]


def revoke_token(db: Database, token_id: int) -> None:
    with db.write_session() as s:
        if not repo.revoke(s, token_id, datetime.now(UTC)):
            raise NotFound(f"no active token with id {token_id}")


class RateLimiter:
    """Token buckets per API token: ``rate_per_s`` refilled continuously, ``burst`` deep.

    Thread-safe; state is per process. ``rate_per_s == 0`` turns it off.
    """

    def __init__(self, rate_per_s: float, burst: int,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.rate_per_s = rate_per_s
        self.burst = float(burst)
        self._clock = clock
        self._buckets: dict[int, tuple[float, float]] = {}
        self._lock = threading.Lock()

    def check(self, key: int) -> None:
        """Take one request from ``key``'s bucket or raise :class:`RateLimited`."""
        if self.rate_per_s <= 0:
            return
        now = self._clock()
        with self._lock:
            level, last = self._buckets.get(key, (self.burst, now))
            level = min(self.burst, level + (now - last) * self.rate_per_s)
            if level < 1.0:
                self._buckets[key] = (level, now)
                wait_s = (1.0 - level) / self.rate_per_s
                raise RateLimited(f"more than {self.rate_per_s:g} requests/s for this token; "
                                  f"retry after {wait_s:.2f} s", retry_after_s=wait_s)
            self._buckets[key] = (level - 1.0, now)

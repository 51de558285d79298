"""Dependencies of the routers, as named ``Annotated`` aliases.

- :data:`DatabaseDep`: the service's :class:`fleet.db.engine.Database`
  (tests replace :func:`get_database` through ``app.dependency_overrides``);
- :data:`CurrentPrincipal`: the caller of a valid bearer token, after the
  per-token rate limit;
- :data:`ReaderDep`, :data:`AdminDep`: the caller, if the scope allows it.

Imports FastAPI and :mod:`fleet`.
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass, field
from typing import Annotated

from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from fleet.db.engine import Database
from fleet.metrics import Metrics
from fleet.services.auth import Principal, RateLimiter, authenticate
from fleet.services.ranking import warm_cache
from fleet.settings import Settings

__all__ = [
    "AdminDep",
    "CurrentPrincipal",
    "DatabaseDep",
    "FleetState",
    "MetricsDep",
    "ReaderDep",
    "SettingsDep",
    "get_database",
    "get_principal",
    "state_of",
]

_log = logging.getLogger("fleet")


@dataclass
class FleetState:
    """What one app instance holds: settings, the (lazily opened) database, limiter, metrics."""

    settings: Settings
    limiter: RateLimiter
    metrics: Metrics = field(default_factory=Metrics)
    _database: Database | None = None
    _lock: threading.Lock = field(default_factory=threading.Lock)
    ranking_warmup_s: float | None = None
    """How long the last ranking warm-up took (None: none finished yet)."""

    def database(self) -> Database:
        with self._lock:
            if self._database is None:
                self._database = Database(self.settings)
            return self._database

    def warm_ranking_in_background(self, db: Database | None = None) -> None:
        """Fill the ranking cache of ``db`` (default: the configured database) in a daemon
        thread (see :func:`warm_cache`); a ranking asked for meanwhile waits for it
        instead of reading everyone a second time."""

        def warm() -> None:
            started = time.perf_counter()
            try:
                n = warm_cache(db or self.database())
            except Exception as exc:  # the service runs on; the first ranking reads then
                _log.warning("ranking cache not warmed: %s", exc)
                return
            self.ranking_warmup_s = time.perf_counter() - started
            _log.info("ranking cache warm: %d customers in %.1f s", n, self.ranking_warmup_s)

        threading.Thread(target=warm, name="warm-ranking", daemon=True).start()

    def close(self) -> None:
        with self._lock:
            if self._database is not None:
                self._database.dispose()
                self._database = None


def state_of(request: Request) -> FleetState:
    state: FleetState = request.app.state.fleet
    return state


# These three are ``async`` although they do not await: FastAPI runs a plain ``def``
# dependency in its thread pool, a hop that cost more than the lookup on every request.
async def get_database(request: Request) -> Database:
    """The configured database (opened on first use)."""
    return state_of(request).database()


async def get_settings(request: Request) -> Settings:
    return state_of(request).settings


async def get_metrics(request: Request) -> Metrics:
    return state_of(request).metrics


DatabaseDep = Annotated[Database, Depends(get_database)]
SettingsDep = Annotated[Settings, Depends(get_settings)]
MetricsDep = Annotated[Metrics, Depends(get_metrics)]
_bearer = HTTPBearer(auto_error=False, description="a token from 'motoprofile fleet token create'")


def get_principal(request: Request, db: DatabaseDep,
                  credentials: Annotated[HTTPAuthorizationCredentials | None,
                                         Depends(_bearer)]) -> Principal:
    """The caller; :class:`fleet.errors.NotAuthenticated` or ``RateLimited`` otherwise."""
    principal = authenticate(db, credentials.credentials if credentials else None)
    state_of(request).limiter.check(principal.token_id)
    return principal


CurrentPrincipal = Annotated[Principal, Depends(get_principal)]


def require_reader(p: CurrentPrincipal) -> Principal:
    p.require_reader()
    return p


def require_admin(p: CurrentPrincipal) -> Principal:
    p.require_admin()
    return p


ReaderDep = Annotated[Principal, Depends(require_reader)]
AdminDep = Annotated[Principal, Depends(require_admin)]

"""Fixtures of the fleet tests: a throwaway database on SQLite and on PostgreSQL.

Every API test runs on both backends. SQLite gets a fresh file per test;
PostgreSQL a throwaway database per test session (created and dropped here,
emptied between tests), on the server named by MOTOPROFILE_TEST_POSTGRES_URL
(.ci/setup.d/20-postgresql.sh starts one and sets it). Without that variable
the PostgreSQL cases skip and say so. The app under test gets the database
through ``app.dependency_overrides``; its configured URL points nowhere.

The tests mirror ``fleet/`` (``api/``, ``cli/``, ``dashboard/``, ``db/``,
``population/``, ``services/``; ``test_cells.py`` for ``fleet/cells.py``);
the cross-cutting ones stay here: load, hostile uploads, fuzzing,
Schemathesis, slow clients and the service's operations (``test_ops.py``).
These fixtures serve them all; helpers that a test module imports come from
here as ``from ..conftest import ...`` (``--import-mode=importlib``).
"""

from __future__ import annotations

import os
import uuid
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from sqlalchemy import text

from fleet.api.deps import get_database
from fleet.app import create_app
from fleet.db.engine import Database, normalise_url
from fleet.db.migrate import upgrade
from fleet.services.auth import create_token
from fleet.settings import Settings

warnings.filterwarnings("ignore", message=".*httpx2.*")
from fastapi.testclient import TestClient  # noqa: E402

PG_ENV = "MOTOPROFILE_TEST_POSTGRES_URL"
TABLES = "tokens, logs, customers, damage_matrices"


def _pg_admin_connect(url: str) -> Any:
    import psycopg

    u = normalise_url(url)
    return psycopg.connect(host=u.host, port=u.port or 5432, user=u.username,
                           password=u.password, dbname=u.database, autocommit=True)


@pytest.fixture(scope="session")
def postgres_url() -> Iterator[str]:
    """URL of a throwaway PostgreSQL database for this test session (migrated)."""
    base = os.environ.get(PG_ENV)
    if not base:
        pytest.skip(f"{PG_ENV} is not set: no PostgreSQL server for the fleet tests "
                    "(.ci/setup.d/20-postgresql.sh starts one and sets it)")
    name = f"mp_test_{uuid.uuid4().hex[:12]}"
    with _pg_admin_connect(base) as conn:
        conn.execute(f'CREATE DATABASE "{name}"')
    url = normalise_url(base).set(database=name).render_as_string(hide_password=False)
    db = Database(Settings(database_url=url))
    upgrade(db)
    db.dispose()
    try:
        yield url
    finally:
        with _pg_admin_connect(base) as conn:
            conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


def make_database(backend: str, tmp_path: Path, request: pytest.FixtureRequest,
                  **settings: Any) -> Database:
    if backend == "sqlite":
        db = Database(Settings(database_url=f"sqlite:///{tmp_path}/fleet.sqlite3", **settings))
        upgrade(db)
        return db
    url = request.getfixturevalue("postgres_url")
    db = Database(Settings(database_url=url, **settings))
    with db.engine.begin() as conn:
        conn.execute(text(f"TRUNCATE {TABLES} RESTART IDENTITY CASCADE"))
    return db


def module_database(request: pytest.FixtureRequest,
                    tmp_path_factory: pytest.TempPathFactory) -> Database:
    """A migrated database for a module-scoped fixture with params sqlite/postgresql: a
    new SQLite file, or the session's PostgreSQL database emptied."""
    if request.param == "sqlite":
        path = tmp_path_factory.mktemp(request.module.__name__.rsplit(".", 1)[-1])
        db = Database(Settings(database_url=f"sqlite:///{path}/fleet.sqlite3"))
        upgrade(db)
        return db
    db = Database(Settings(database_url=request.getfixturevalue("postgres_url")))
    with db.engine.begin() as conn:
        conn.execute(text(f"TRUNCATE {TABLES} RESTART IDENTITY CASCADE"))
    return db


@pytest.fixture(params=["sqlite", "postgresql"])
def backend(request: pytest.FixtureRequest) -> str:
    return str(request.param)


@pytest.fixture
def database(backend: str, tmp_path: Path, request: pytest.FixtureRequest) -> Iterator[Database]:
    db = make_database(backend, tmp_path, request)
    yield db
    db.dispose()


def make_client(db: Database, **settings: Any) -> TestClient:
    """A client of a fresh app whose database is ``db`` (dependency override)."""
    settings.setdefault("rate_limit_per_s", 0)
    app = create_app(Settings(database_url="sqlite:////nonexistent/configured.sqlite3",
                              **settings))
    app.dependency_overrides[get_database] = lambda: db
    return TestClient(app, raise_server_exceptions=False)


@pytest.fixture
def client(database: Database) -> Iterator[TestClient]:
    with make_client(database) as c:
        yield c


class Tokens:
    """Bearer headers for each scope (vehicle tokens for bike-1 and bike-2)."""

    def __init__(self, db: Database) -> None:
        def h(scope: str, vehicle: str | None = None) -> dict[str, str]:
            return {"Authorization": f"Bearer {create_token(db, scope, vehicle).token}"}

        self.admin = h("admin")
        self.analyst = h("analyst")
        self.bike1 = h("vehicle", "bike-1")
        self.bike2 = h("vehicle", "bike-2")


@pytest.fixture
def tokens(database: Database) -> Tokens:
    return Tokens(database)

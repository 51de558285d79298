"""Alembic migrations of a database made by an earlier version, on SQLite and PostgreSQL."""

from __future__ import annotations

import json
import uuid
from collections.abc import Iterator
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pytest
from sqlalchemy import text

from fleet.db.engine import Database, normalise_url
from fleet.db.migrate import current_revision, head_revision, upgrade
from fleet.services.matrices import get_matrix, list_matrices, put_matrix
from onboard.damage_matrix import DamageMatrix, to_json_dict

from ..conftest import PG_ENV, _pg_admin_connect


@pytest.fixture
def empty_database(backend: str, tmp_path: Path) -> Iterator[Database]:
    """A database with no tables at all (PostgreSQL: a throwaway one of its own)."""
    import os

    from fleet.settings import Settings

    if backend == "sqlite":
        db = Database(Settings(database_url=f"sqlite:///{tmp_path}/old.sqlite3"))
        yield db
        db.dispose()
        return
    base = os.environ.get(PG_ENV)
    if not base:
        pytest.skip(f"{PG_ENV} is not set: no PostgreSQL server")
    name = f"mp_migrate_{uuid.uuid4().hex[:12]}"
    with _pg_admin_connect(base) as conn:
        conn.execute(f'CREATE DATABASE "{name}"')
    db = Database(Settings(database_url=normalise_url(base).set(database=name)
                           .render_as_string(hide_password=False)))
    try:
        yield db
    finally:
        db.dispose()
        with _pg_admin_connect(base) as conn:
            conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


def _matrix(statistic: str, factor: float) -> dict:
    return to_json_dict(DamageMatrix.from_array("fz_front_n", "vertical",
                                                np.full((8, 12), factor), statistic=statistic,
                                                source="replay"))


def test_0002_keeps_each_stored_matrix_its_statistic_and_version(empty_database) -> None:
    db = empty_database
    upgrade(db, "0001_initial")
    # what 'fleet matrices import OUT/*.json' stored before: one load, versions 1, 2, 3
    old = [(1, _matrix("median", 1.0)), (2, _matrix("max", 4.0)), (3, _matrix("min", 0.5))]
    with db.write_engine.begin() as conn:
        for version, doc in old:
            conn.execute(text("INSERT INTO damage_matrices (load, version, kind, document, "
                              "created_at) VALUES ('fz_front_n', :v, 'vertical', :d, :t)"),
                         {"v": version, "d": json.dumps(doc), "t": datetime.now(UTC)})
    upgrade(db)
    assert current_revision(db) == head_revision()
    # the ranking's default series is the median one, no longer the newest row (the min)
    assert get_matrix(db, "fz_front_n").matrix.statistic == "median"
    for version, doc in old:
        stored = get_matrix(db, "fz_front_n", version, doc["statistic"])
        assert to_json_dict(stored.matrix) == doc
    assert [(m.matrix.statistic, m.version) for m in list_matrices(db)] == [
        ("median", 1), ("min", 3), ("max", 2)]
    # a series goes on from its own largest version
    assert put_matrix(db, "fz_front_n", _matrix("median", 2.0)).version == 2
    assert put_matrix(db, "fz_front_n", _matrix("min", 0.25)).version == 4
    assert get_matrix(db, "fz_front_n", statistic="max").version == 2

"""/v1/health reports a database that cannot store a log: full, at its size limit, read-only.

Before, health read the schema revision only and said "ok" while every upload got
503. Each case here makes uploads fail for real, checks that they do, and that
health then answers 503 and says why; then undoes it and health recovers:
- SQLite at ``max_page_count`` (no privileges needed);
- SQLite on a real, tiny file system filled to the last byte (a tmpfs; skipped
  where this process may not mount one);
- PostgreSQL in read-only mode (``default_transaction_read_only``, as on a standby
  after a failover).
And the write probe is rate-limited: a flood of health requests makes one write.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
from pathlib import Path

import pytest
from sqlalchemy import event

from fleet.db.engine import Database
from fleet.db.migrate import upgrade
from fleet.services.auth import create_token
from fleet.services.health import WriteProbe
from fleet.settings import Settings
from fleet.testing import make_log
from onboard.classified_log import to_json_dict

from ..conftest import _pg_admin_connect, make_client, make_database


def _post(client, token: str, index: int, n_seconds: int = 600):
    return client.post("/v1/logs", json=to_json_dict(make_log("bike-1", index, n_seconds)),
                       headers={"Authorization": f"Bearer {token}"})


def _limit_pages(db: Database, pages: int) -> None:
    """Every new connection of ``db`` gets ``PRAGMA max_page_count = pages`` (a per-connection
    setting in SQLite), as if the database had reached its size limit."""
    db.dispose()
    for engine in (db.engine, db.write_engine):
        event.listen(engine, "connect",
                     lambda conn, _rec: conn.execute(f"PRAGMA max_page_count = {pages}"))


def test_sqlite_at_its_size_limit_is_reported_full(tmp_path: Path, request) -> None:
    db = make_database("sqlite", tmp_path, request)
    token = create_token(db, "admin").token
    with make_client(db, health_probe_s=0) as c:
        r = c.get("/v1/health")
        assert r.status_code == 200 and r.json()["writable"] is True
        assert r.json()["free_bytes"] > 64 * 2**20
        assert _post(c, token, 0).status_code == 201
        with db.engine.connect() as conn:
            pages = int(conn.exec_driver_sql("PRAGMA page_count").scalar() or 0)
        _limit_pages(db, pages)
        assert _post(c, token, 1).status_code == 503  # what the probe must foresee
        r = c.get("/v1/health")
        assert r.status_code == 503 and r.json()["status"] == "degraded"
        assert r.json()["database"].startswith("full:")
        assert "MOTOPROFILE_HEALTH_MIN_FREE_BYTES" in r.json()["database"]
        assert r.json()["free_bytes"] < 64 * 2**20
    db.dispose()


@contextlib.contextmanager
def tiny_disk(where: Path, size: str = "4m"):
    where.mkdir()
    try:
        subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size},mode=0700", "tmpfs",
                        str(where)], check=True, capture_output=True)
    except (OSError, subprocess.CalledProcessError) as exc:
        pytest.skip(f"cannot mount a tmpfs here (needs root): {exc}")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], check=False)


def test_sqlite_on_a_full_disk(tmp_path: Path) -> None:
    with tiny_disk(tmp_path / "disk") as disk:
        settings = {"health_probe_s": 0, "health_min_free_bytes": 512 * 1024}
        db = Database(Settings(database_url=f"sqlite:///{disk}/fleet.sqlite3"))
        upgrade(db)
        token = create_token(db, "admin").token
        try:
            with make_client(db, **settings) as c:
                assert c.get("/v1/health").status_code == 200
                assert _post(c, token, 0).status_code == 201
                filler = disk / "filler"
                with filler.open("wb") as f, contextlib.suppress(OSError):
                    while True:  # until ENOSPC: the disk is full
                        f.write(b"\0" * 65536)
                        f.flush()
                uploads = [_post(c, token, i, 3600).status_code for i in range(1, 4)]
                assert 503 in uploads  # the disk is full for real
                r = c.get("/v1/health")
                assert r.status_code == 503, r.json()
                assert r.json()["database"].startswith(("full:", "cannot write:"))
                filler.unlink()
                r = c.get("/v1/health")
                assert r.status_code == 200, r.json()  # room again: healthy again
                assert _post(c, token, 9).status_code == 201
        finally:
            db.dispose()


def test_postgres_read_only_is_reported(request, tmp_path: Path) -> None:
    db = make_database("postgresql", tmp_path, request)
    token = create_token(db, "admin").token
    name = db.url.database
    admin_url = os.environ["MOTOPROFILE_TEST_POSTGRES_URL"]
    with make_client(db, health_probe_s=0) as c:
        assert c.get("/v1/health").status_code == 200
        with _pg_admin_connect(admin_url) as conn:
            conn.execute(f'ALTER DATABASE "{name}" SET default_transaction_read_only = on')
        try:
            db.dispose()  # new sessions are read-only, as on a standby
            assert _post(c, token, 0).status_code == 503
            r = c.get("/v1/health")
            assert r.status_code == 503 and r.json()["writable"] is False
            assert "read-only" in r.json()["database"]
            assert r.json()["free_bytes"] is None  # PostgreSQL does not say
        finally:
            with _pg_admin_connect(admin_url) as conn:
                conn.execute(f'ALTER DATABASE "{name}" RESET default_transaction_read_only')
            db.dispose()
        assert c.get("/v1/health").status_code == 200
    db.dispose()


def test_the_write_probe_is_rate_limited(database) -> None:
    with make_client(database, health_probe_s=3600) as c:
        for _ in range(50):  # health needs no token: anyone may flood it
            assert c.get("/v1/health").status_code == 200
        probe = WriteProbe.of(database, 3600, 0)
        assert probe.runs == 1 and probe.last is not None and probe.last.wrote
        assert "motoprofile_database_writable 1" in c.get("/v1/metrics").text
    with make_client(database, health_probe_s=0) as c:
        database.derived.pop("health")
        for _ in range(3):
            c.get("/v1/health")
        assert WriteProbe.of(database, 0, 0).runs == 3

"""fleet.db.engine: SQLite writers of different processes queue on the write-lock file; a new
database and its folder are private to their owner."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from sqlalchemy import text

from fleet.db.engine import Database, loose_permissions
from fleet.db.migrate import upgrade
from fleet.settings import Settings

fcntl = pytest.importorskip("fcntl", reason="the write-lock file needs fcntl (not on Windows)")


def _locked(path: Path) -> bool:
    """Whether another descriptor (as in another worker process) holds ``path``'s flock."""
    fd = os.open(path, os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)
    return False


def test_a_sqlite_write_session_holds_the_process_lock(tmp_path: Path) -> None:
    # SQLite's own busy handler polls with sleeps of up to 100 ms; writers of other
    # worker processes must instead block on this flock, released at commit
    db = Database(Settings(database_url=f"sqlite:///{tmp_path}/fleet.sqlite3"))
    upgrade(db)
    lock = tmp_path / "fleet.sqlite3.writelock"
    with db.write_session() as s:
        s.execute(text("UPDATE change_counter SET seq = seq + 1"))
        assert _locked(lock)
    assert not _locked(lock)
    with pytest.raises(RuntimeError), db.write_session():  # released on errors too
        assert _locked(lock)
        raise RuntimeError("boom")
    assert not _locked(lock)
    with db.session() as s:  # readers never take it
        assert not _locked(lock)
        assert s.execute(text("SELECT seq FROM change_counter")).scalar() == 1
    db.dispose()


def _kill_pool_connections(db: Database) -> None:
    """What a server restart does to the pool: every connection to the database dies
    (killed from a connection outside the pool)."""
    from ..conftest import _pg_admin_connect

    with _pg_admin_connect(db.url.render_as_string(hide_password=False)) as conn:
        conn.execute("SELECT pg_terminate_backend(pid) FROM pg_stat_activity "
                     "WHERE datname = current_database() AND pid <> pg_backend_pid()")


def test_postgres_connections_that_died_are_replaced_without_an_error(request) -> None:
    # no pool pre-ping (a round trip per checkout): a restarted server's dead connections
    # fail once, SQLAlchemy drops the pool, and the service retries on a fresh one
    import json

    from sqlalchemy.exc import DBAPIError

    from fleet.services.auth import Principal, authenticate, create_token
    from fleet.services.ingest import ingest_log
    from fleet.testing import make_log
    from onboard.classified_log import to_json_dict

    from ..conftest import make_database

    db = make_database("postgresql", Path("."), request)
    token = create_token(db, "admin").token
    assert authenticate(db, token).scope == "admin"
    _kill_pool_connections(db)
    with pytest.raises(DBAPIError) as info, db.autocommit() as conn:  # without the retry
        conn.execute(text("SELECT 1"))
    assert info.value.connection_invalidated
    assert authenticate(db, token).scope == "admin"
    _kill_pool_connections(db)
    assert authenticate(db, token).scope == "admin"  # the retry took a fresh connection
    _kill_pool_connections(db)
    body = json.dumps(to_json_dict(make_log("bike-1", 0, 60))).encode()
    assert ingest_log(db, body, Principal(0, "admin", None)).created
    db.dispose()


@pytest.fixture
def usual_umask():
    old = os.umask(0o022)  # what most systems give a user: new files 0644, folders 0755
    yield
    os.umask(old)


def test_a_new_sqlite_database_and_its_folder_are_private(tmp_path: Path, usual_umask) -> None:
    from fleet.services.auth import create_token

    path = tmp_path / "data" / "fleet.sqlite3"
    db = Database(Settings(database_url=f"sqlite:///{path}"))
    upgrade(db)
    create_token(db, "admin")  # a write: SQLite makes -wal and -shm, the writers' lock file
    mode = {p.name: p.stat().st_mode & 0o777 for p in [path.parent, *path.parent.iterdir()]}
    assert mode == {"data": 0o700, "fleet.sqlite3": 0o600, "fleet.sqlite3-wal": 0o600,
                    "fleet.sqlite3-shm": 0o600, "fleet.sqlite3.writelock": 0o600}
    assert loose_permissions(path) == []
    db.dispose()


def test_existing_files_keep_their_mode_and_are_named_if_others_can_read_them(
        tmp_path: Path, usual_umask) -> None:
    # created by an older version (or by hand): not changed behind the owner's back, but
    # fleet serve warns with the names loose_permissions gives
    path = tmp_path / "fleet.sqlite3"
    path.touch(mode=0o644)
    tmp_path.chmod(0o755)
    db = Database(Settings(database_url=f"sqlite:///{path}"))
    upgrade(db)
    db.dispose()
    assert path.stat().st_mode & 0o777 == 0o644
    assert loose_permissions(path) == [f"{tmp_path} (mode 0755)", f"{path} (mode 0644)"]
    tmp_path.chmod(0o711)  # others may pass through, not list: fine
    path.chmod(0o600)
    assert loose_permissions(path) == []

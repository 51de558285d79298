"""fleet.db.engine: SQLite writers of different processes queue on the write-lock file."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from sqlalchemy import text

from fleet.db.engine import Database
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

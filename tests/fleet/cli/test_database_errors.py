"""Every ``motoprofile fleet`` command that takes --database: a database it cannot use is
one line on stderr that says what to do (exit 2), never a traceback (issue 14 item 8)."""

from __future__ import annotations

import argparse
import socket
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
from sqlalchemy import text
from sqlalchemy.exc import OperationalError

import motoprofile.cli
from fleet.db.engine import Database
from fleet.db.migrate import upgrade
from fleet.settings import Settings
from motoprofile.cli import build_parser, main

# argv after 'fleet' of every command with --database (checked against the parser below)
COMMANDS = {
    "serve": ["serve"],
    "migrate": ["migrate"],
    "token create": ["token", "create", "--scope", "admin"],
    "token list": ["token", "list"],
    "token revoke": ["token", "revoke", "1"],
    "matrices import": ["matrices", "import", "m.json"],
    "matrices export": ["matrices", "export", "fz_front_n", "-o", "out.json"],
    "matrices list": ["matrices", "list"],
    "rank": ["rank", "--load", "fz_front_n"],
    "customers list": ["customers", "list"],
    "customers show": ["customers", "show", "bike-1"],
    "customers profile": ["customers", "profile", "bike-1", "-o", "p.json"],
    "customers delete": ["customers", "delete", "bike-1"],
    "logs list": ["logs", "list", "bike-1"],
    "logs delete": ["logs", "delete", "some-log-id"],
    "population": ["population", "--customers", "10", "--bootstrap", "0", "--quiet"],
}
REFUSED = "postgresql://fleet:secret@127.0.0.1:1/fleet"  # port 1: nothing listens


@pytest.fixture(autouse=True)
def only_fleet(monkeypatch) -> None:
    monkeypatch.setattr(motoprofile.cli, "_GROUPS", ("fleet.cli",))


def _with_database(parser: argparse.ArgumentParser, name: str = "") -> Iterator[str]:
    """The names of the commands (and actions) of ``parser`` that take --database."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        if any("--database" in a.option_strings for a in parser._actions):
            yield name
        return
    for sub_name, sub in subs[0].choices.items():
        yield from _with_database(sub, f"{name} {sub_name}".strip())


def test_the_table_names_every_command_with_a_database() -> None:
    fleet = build_parser()._subparsers._group_actions[0].choices["fleet"]  # type: ignore
    assert set(_with_database(fleet)) == set(COMMANDS)


def one_line_error(capsys, argv: list[str]) -> str:
    capsys.readouterr()
    assert main(["fleet", *argv]) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("motoprofile: error: "), captured.err
    assert "Traceback" not in captured.err and captured.out == ""
    return lines[0]


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_an_unreachable_postgresql_server(command, capsys) -> None:
    line = one_line_error(capsys, [*COMMANDS[command], "--database", REFUSED])
    assert "cannot use the database postgresql+psycopg://fleet:***@127.0.0.1:1/fleet" in line
    assert "Connection refused" in line and "is the PostgreSQL server running" in line
    assert "secret" not in line


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_postgresql_without_the_postgres_extra(command, capsys, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "psycopg", None)  # as if not installed
    line = one_line_error(capsys, [*COMMANDS[command], "--database", REFUSED])
    assert "needs the psycopg driver" in line and "pip install 'motoprofile[postgres]'" in line


@pytest.fixture
def silent_server() -> Iterator[int]:
    """A TCP port that accepts connections and never says a word."""
    server = socket.create_server(("127.0.0.1", 0))
    held: list[socket.socket] = []
    stop = threading.Event()

    def accept() -> None:
        server.settimeout(0.1)
        while not stop.is_set():
            try:
                held.append(server.accept()[0])
            except TimeoutError:
                continue

    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    yield server.getsockname()[1]
    stop.set()
    thread.join()
    for c in held:
        c.close()
    server.close()


def test_a_server_that_never_answers_times_out_in_one_line(silent_server, capsys) -> None:
    url = f"postgresql://fleet:secret@127.0.0.1:{silent_server}/fleet?connect_timeout=1"
    line = one_line_error(capsys, ["migrate", "--database", url])
    assert "timeout" in line and "cannot use the database" in line


def test_a_file_that_is_not_a_database(tmp_path: Path, capsys) -> None:
    (tmp_path / "fleet.sqlite3").write_bytes(b"not a database, " * 512)
    line = one_line_error(capsys, ["token", "list", "--database",
                                   f"sqlite:///{tmp_path}/fleet.sqlite3"])
    assert "file is not a database" in line


def test_a_database_of_a_newer_motoprofile(tmp_path: Path, capsys) -> None:
    url = f"sqlite:///{tmp_path}/fleet.sqlite3"
    db = Database(Settings(database_url=url))
    upgrade(db)
    with db.write_engine.begin() as conn:
        conn.execute(text("UPDATE alembic_version SET version_num = '0099_future'"))
    db.dispose()
    line = one_line_error(capsys, ["rank", "--load", "x", "--database", url])
    assert "0099_future" in line and "upgrade motoprofile" in line


def test_a_database_that_fails_in_the_middle_of_a_command(tmp_path: Path, capsys,
                                                          monkeypatch) -> None:
    import fleet.services.auth

    def gone(*args, **kwargs):
        # what SQLAlchemy raises when the server closes the connection mid-command
        raise OperationalError("SELECT ...", {}, Exception("server closed the connection "
                                                           "unexpectedly"))

    monkeypatch.setattr(fleet.services.auth, "list_tokens", gone)
    line = one_line_error(capsys, ["token", "list", "--database",
                                   f"sqlite:///{tmp_path}/fleet.sqlite3"])
    assert "server closed the connection unexpectedly" in line

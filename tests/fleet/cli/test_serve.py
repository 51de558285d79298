"""``motoprofile fleet serve`` as a process: workers die with it, a busy port is one line."""

from __future__ import annotations

import os
import signal
import socket
import time
from pathlib import Path

import httpx
import pytest

from fleet.errors import FleetConfigError
from fleet.server import check_port_free

from ..test_load import _free_port, _start_server

pytestmark = pytest.mark.slow


def _children(pid: int) -> list[int]:
    """Pids whose parent is ``pid`` (from /proc)."""
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()  # after "pid (comm) "
        if int(fields[1]) == pid:
            out.append(int(entry.name))
    return out


def _running(pid: int) -> bool:
    """Whether ``pid`` exists and is not a zombie waiting to be reaped."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2] != "Z"


def _port_free(port: int) -> bool:
    try:
        check_port_free("127.0.0.1", port)
    except FleetConfigError:
        return False
    return True


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads workers from /proc")
def test_workers_die_with_a_killed_parent_and_the_port_is_free_for_a_restart(
        tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path}/fleet.sqlite3"
    port = _free_port()
    log = tmp_path / "server.log"
    first = _start_server(url, port, log)  # --workers 2
    second = None
    try:
        workers = [p for p in _children(first.pid) if _running(p)]
        assert len(workers) >= 2, log.read_text()  # two workers (and the resource tracker)
        first.send_signal(signal.SIGKILL)  # the supervisor alone, as the OOM killer does
        first.wait(timeout=10)
        deadline = time.monotonic() + 30  # "a few seconds"; generous on a loaded machine
        while time.monotonic() < deadline and (not _port_free(port)
                                                or any(_running(p) for p in workers)):
            time.sleep(0.2)
        assert _port_free(port), "the workers still hold the port after their parent died"
        assert not [p for p in workers if _running(p)]
        second = _start_server(url, port, log)  # a restart works
        assert httpx.get(f"http://127.0.0.1:{port}/v1/health", timeout=10).status_code == 200
    finally:
        for proc in (first, second):
            if proc is not None:
                try:
                    os.killpg(proc.pid, signal.SIGKILL if proc is first else signal.SIGTERM)
                except ProcessLookupError:
                    pass
                proc.wait(timeout=30)


def test_a_port_in_use_is_one_line_not_a_traceback(tmp_path: Path, capsys,
                                                    monkeypatch) -> None:
    import motoprofile.cli
    from motoprofile.cli import main

    monkeypatch.setattr(motoprofile.cli, "_GROUPS", ("fleet.cli",))
    with socket.create_server(("127.0.0.1", 0)) as busy:
        port = busy.getsockname()[1]
        code = main(["fleet", "serve", "--database", f"sqlite:///{tmp_path}/f.sqlite3",
                     "--port", str(port), "--workers", "1"])
    err = capsys.readouterr().err
    assert code == 2
    assert f"cannot listen on 127.0.0.1:{port}" in err and "--port" in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_serve_warns_about_database_files_others_can_read(tmp_path: Path, capsys,
                                                          monkeypatch) -> None:
    # files made by an older version (0644) are not changed behind the owner's back, but named
    import fleet.server
    import motoprofile.cli
    from motoprofile.cli import main

    monkeypatch.setattr(motoprofile.cli, "_GROUPS", ("fleet.cli",))
    started: list[int] = []
    monkeypatch.setattr(fleet.server, "serve", lambda settings, **kw: started.append(kw["port"]))
    db = tmp_path / "fleet.sqlite3"
    db.touch(mode=0o644)
    db.chmod(0o644)
    tmp_path.chmod(0o700)
    port = _free_port()
    assert main(["fleet", "serve", "--database", f"sqlite:///{db}", "--port", str(port)]) == 0
    err = capsys.readouterr().err
    assert started == [port]
    assert f"warning: {db} (mode 0644) is open to other users" in err and "chmod go-rwx" in err
    db.chmod(0o600)
    assert main(["fleet", "serve", "--database", f"sqlite:///{db}", "--port", str(port)]) == 0
    assert "warning" not in capsys.readouterr().err

"""``motoprofile onboard run``: live classification, spool, MCAP, across processes, kill -9."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import can
import pytest

from motoprofile.cli import main
from onboard.can.dbc import DEMO_DBC, DEMO_SIGNAL_MAP
from onboard.can.frames import messages_from_frames
from onboard.can.live import open_bus
from onboard.can.mcap_format import read_recording
from onboard.can.synth import ride_frames
from onboard.classified_log import read_classified_log
from onboard.spool import Spool
from onboard.testing import Leg, scenario_ride
from onboard.vehicle import default_vehicle

MOTOPROFILE = [sys.executable, "-m", "motoprofile"]


def _classes(log) -> list:
    return [r.road_class for r in log.seconds]


def _agree(a: list, b: list) -> float:
    n = max(len(a), len(b))
    return sum(x == y for x, y in zip(a, b, strict=False)) / n


def test_help(capsys) -> None:
    with pytest.raises(SystemExit):
        main(["onboard", "run", "--help"])
    out = capsys.readouterr().out
    for word in ("--bus", "--spool", "--record", "ignition", "--standstill-end-s",
                 "--signal-timeout-s", "dropped", "examples:"):
        assert word in out


def _send_when_listened(channel: str, frames) -> threading.Thread:
    from can.interfaces import virtual

    def play() -> None:
        end = time.monotonic() + 20
        while not virtual.channels.get(channel) and time.monotonic() < end:
            time.sleep(0.01)
        with can.Bus(interface="virtual", channel=channel, preserve_timestamps=True) as tx:
            for m in messages_from_frames(frames):
                tx.send(m)

    t = threading.Thread(target=play, daemon=True)
    t.start()
    return t


def test_run_on_a_virtual_bus_spools_the_ride(tmp_path: Path, capsys) -> None:
    ride = scenario_ride(default_vehicle(), [Leg(200, "D", 10.0)], seed=6)
    from onboard.can.dbc import load_dbc

    frames = ride_frames(ride, load_dbc(DEMO_DBC), start_s=1777624200.0)
    _send_when_listened("run-cli", frames)
    assert main(["onboard", "run", "--bus", "virtual:run-cli", "--once", "--spool",
                 str(tmp_path / "spool"), "--record", str(tmp_path / "rec"), "--json",
                 "--vehicle-id", "bike-7", "--quiet"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["end_reasons"] == ["ignition_off"] and doc["dropped"] == 0
    log = read_classified_log(doc["spooled"][0])
    assert log.vehicle_id == "bike-7" and "D" in _classes(log)
    assert log.start_time.isoformat().startswith("2026-05-01T08:30:00")
    # classify on the recording gives the same seconds.
    out = tmp_path / "mcap.json"
    assert main(["onboard", "classify", doc["recordings"][0], "-o", str(out),
                 "--vehicle-id", "bike-7"]) == 0
    assert _classes(read_classified_log(out)) == _classes(log)


def test_bad_bus_and_map_are_clear_errors(tmp_path: Path, capsys) -> None:
    assert main(["onboard", "run", "--bus", "nosuch:0", "--spool", str(tmp_path)]) == 2
    assert "unknown python-can interface" in capsys.readouterr().err
    bad = tmp_path / "m.toml"
    bad.write_text(DEMO_SIGNAL_MAP.read_text().replace('"Imu"', '"Imu2"'))
    assert main(["onboard", "run", "--bus", "virtual:x", "--signals", str(bad),
                 "--spool", str(tmp_path)]) == 2
    assert "'Imu2' is not in the DBC" in capsys.readouterr().err


# -- across processes on udp_multicast (loopback only) ------------------------------------

def _bus(group: str) -> list[str]:
    # One group per test, so parallel test workers never hear each other.
    return ["--bus", f"udp_multicast:{group}", "--bus-option", "loopback=true"]


def _start_run(tmp_path: Path, group: str, *extra: str) -> subprocess.Popen:
    # stderr (the status line) goes to a file: a full pipe would stall the process.
    log = open(tmp_path / f"run-{time.monotonic_ns()}.err", "w")
    proc = subprocess.Popen(
        [*MOTOPROFILE, "onboard", "run", *_bus(group), "--spool", str(tmp_path / "spool"),
         "--record", str(tmp_path / "rec"), "--json", "--flush-s", "1", *extra],
        stdout=subprocess.PIPE, stderr=log, text=True, cwd=tmp_path)
    proc.err_path = Path(log.name)  # type: ignore[attr-defined]
    log.close()
    return proc


def _wait_listening(proc: subprocess.Popen, timeout_s: float = 30.0) -> None:
    # The status line appears once the bus is open.
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if "bus connected" in proc.err_path.read_text():  # type: ignore[attr-defined]
            return
        time.sleep(0.05)
    raise AssertionError("onboard run did not open the bus")


@pytest.mark.slow
def test_simulate_and_run_in_two_processes_agree_with_classify(tmp_path: Path) -> None:
    pytest.importorskip("msgpack", reason="python-can's udp_multicast needs msgpack")
    group = "239.74.163.21"
    run = _start_run(tmp_path, group, "--once", "--status-interval-s", "0.2")
    _wait_listening(run)
    # python-can's logger on the same bus writes the BLF of the ride.
    rx = open_bus(f"udp_multicast:{group}", {"loopback": True})
    blf = tmp_path / "bus.blf"
    writer = can.BLFWriter(str(blf))
    notifier = can.Notifier(rx, [writer])
    sim = subprocess.run([*MOTOPROFILE, "onboard", "simulate", *_bus(group), "--leg", "150:C:11:60",
                          "--leg", "100:E:7", "--json"], capture_output=True, text=True,
                         timeout=120, check=True)
    out, _ = run.communicate(timeout=60)
    notifier.stop()  # stops (closes) the BLF writer too
    rx.shutdown()
    assert run.returncode == 0, run.err_path.read_text()  # type: ignore[attr-defined]
    doc = json.loads(out)
    assert doc["end_reasons"] == ["ignition_off"] and doc["dropped"] == 0
    assert json.loads(sim.stdout)["sent"] >= doc["frames"]
    live = read_classified_log(doc["spooled"][0])
    assert {"C", "E"} <= set(_classes(live)), live.unclassified_seconds
    for src in (doc["recordings"][0], str(blf)):
        target = tmp_path / (Path(src).name + ".json")
        assert main(["onboard", "classify", src, "-o", str(target)]) == 0
        # issue 4: the same class on at least 99 % of seconds
        assert _agree(_classes(read_classified_log(target)), _classes(live)) >= 0.99, src


@pytest.mark.slow
def test_kill_9_loses_at_most_seconds_and_restarts_in_a_new_file(tmp_path: Path) -> None:
    pytest.importorskip("msgpack", reason="python-can's udp_multicast needs msgpack")
    group = "239.74.163.22"
    run = _start_run(tmp_path, group, "--status-interval-s", "0.2")
    _wait_listening(run)
    sim = subprocess.Popen([*MOTOPROFILE, "onboard", "simulate", *_bus(group), "--leg", "60:C:8",
                            "--repeat", "3"], stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
    spool = Spool(tmp_path / "spool")
    end = time.monotonic() + 90
    while not list(spool.pending()) and time.monotonic() < end:
        time.sleep(0.2)
    spooled = list(spool.pending())
    assert len(spooled) == 1, "the first ride ends with ignition off and is spooled"
    time.sleep(4.0)  # well into the second ride
    os.kill(run.pid, signal.SIGKILL)
    killed_at = time.time()
    run.wait(10)
    files = sorted((tmp_path / "rec").glob("*.mcap"))
    assert len(files) == 1
    rec = read_recording(files)
    assert rec.errors, "a killed recording has no summary: reported"
    assert rec.last_log_time_s is not None and killed_at - rec.last_log_time_s <= 5.0
    # Restart: a new file, the spooled log untouched.
    again = _start_run(tmp_path, group, "--status-interval-s", "0.2")
    _wait_listening(again)
    time.sleep(2.0)
    again.send_signal(signal.SIGTERM)
    out, _ = again.communicate(timeout=30)
    sim.kill()
    sim.wait(10)
    assert json.loads(out)["frames"] > 0
    files2 = sorted((tmp_path / "rec").glob("*.mcap"))
    assert len(files2) == 2 and files2[0] == files[0]
    assert read_recording(files2[1]).errors == []  # stopped cleanly: complete file
    assert next(iter(spool.pending())) == spooled[0]
    assert spool.load(spooled[0]).log_id


def test_run_with_fleet_uploads_the_ride(tmp_path: Path, capsys) -> None:
    from fleet.services.auth import create_token
    from fleet.testing import serve_sqlite
    from onboard.can.dbc import load_dbc

    ride = scenario_ride(default_vehicle(), [Leg(150, "C", 10.0)], seed=8)
    frames = ride_frames(ride, load_dbc(DEMO_DBC), start_s=1777624200.0)
    with serve_sqlite(tmp_path) as (url, db):
        token_file = tmp_path / "bike.token"
        token_file.write_text(create_token(db, "vehicle", "bike-8").token + "\n")
        _send_when_listened("run-fleet", frames)
        assert main(["onboard", "run", "--bus", "virtual:run-fleet", "--once", "--spool",
                     str(tmp_path / "spool"), "--no-record", "--json", "--quiet",
                     "--vehicle-id", "bike-8", "--fleet", url,
                     "--token-file", str(token_file)]) == 0
        doc = json.loads(capsys.readouterr().out)
        assert doc["upload"]["uploaded"] == doc["log_ids"] and len(doc["log_ids"]) == 1
        assert doc["upload"]["left_in_spool"] == 0 and doc["upload"]["error"] is None
        assert list(Spool(tmp_path / "spool").pending()) == []
        import httpx

        admin = create_token(db, "analyst").token
        r = httpx.get(f"{url}/v1/customers/bike-8", headers={"Authorization": f"Bearer {admin}"})
        assert r.status_code == 200 and r.json()["logs"] == 1
    # --fleet without a token is a usage error that says what is missing
    assert main(["onboard", "run", "--bus", "virtual:x", "--fleet", "http://127.0.0.1:1"]) == 2
    assert "--token-file" in capsys.readouterr().err

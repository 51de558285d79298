"""``motoprofile onboard run``: live classification, spool, MCAP, across processes, kill -9."""

from __future__ import annotations

import json
import logging
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import can
import msgpack  # noqa: F401  python-can's udp_multicast needs it: a hard dependency, never skipped
import pytest

from motoprofile.cli import main
from onboard.can.bus import open_bus
from onboard.can.dbc import DEMO_DBC, DEMO_SIGNAL_MAP
from onboard.can.frames import messages_from_frames
from onboard.can.mcap_format import read_recording
from onboard.can.synth import ride_frames
from onboard.classified_log import read_classified_log
from onboard.simulation.ride import Leg, scenario_ride
from onboard.spool import Spool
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


def test_without_bus_python_can_s_configuration_picks_it(tmp_path: Path, capsys,
                                                         monkeypatch) -> None:
    # Issue 18 item 4: no --bus: python-can's own configuration, as can.Bus() reads it.
    for var in ("CAN_INTERFACE", "CAN_CHANNEL", "CAN_BITRATE", "CAN_CONFIG"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.setattr(can, "rc", {})
    monkeypatch.setattr(can.util, "CONFIG_FILES", ["~/.canrc"])
    assert main(["onboard", "run", "--once", "--spool", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err
    assert "no --bus and no bus in python-can's configuration" in err
    assert len(err.strip().splitlines()) == 1
    (tmp_path / ".canrc").write_text("[default]\ninterface = virtual\nchannel = from-rc\n")
    from onboard.can.dbc import load_dbc

    ride = scenario_ride(default_vehicle(), [Leg(120, "C", 10.0)], seed=3)
    _send_when_listened("from-rc", ride_frames(ride, load_dbc(DEMO_DBC), start_s=1777624200.0))
    assert main(["onboard", "run", "--once", "--spool", str(tmp_path / "spool"),
                 "--no-record", "--json", "--quiet"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["bus"] == "virtual:from-rc" and len(doc["spooled"]) == 1
    monkeypatch.setenv("CAN_INTERFACE", "warp_drive")
    assert main(["onboard", "run", "--once", "--spool", str(tmp_path / "s")]) == 2
    assert "names the interface 'warp_drive'" in capsys.readouterr().err


def test_bad_bus_and_map_are_clear_errors(tmp_path: Path, capsys) -> None:
    assert main(["onboard", "run", "--bus", "nosuch:0", "--spool", str(tmp_path)]) == 2
    assert "unknown python-can interface" in capsys.readouterr().err
    bad = tmp_path / "m.toml"
    bad.write_text(DEMO_SIGNAL_MAP.read_text().replace('"Imu"', '"Imu2"'))
    assert main(["onboard", "run", "--bus", "virtual:x", "--signals", str(bad),
                 "--spool", str(tmp_path)]) == 2
    assert "'Imu2' is not in the DBC" in capsys.readouterr().err


def test_a_bad_max_queue_is_refused_before_anything_starts(tmp_path: Path, capsys) -> None:
    # Issue 19 item 7: checked with the other arguments, before the recorder,
    # the bus, the signal handlers and the uploader thread: nothing to undo.
    import signal
    import threading

    handlers = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    threads = threading.active_count()
    assert main(["onboard", "run", "--bus", "virtual:maxq", "--max-queue", "0",
                 "--spool", str(tmp_path / "spool"), "--record", str(tmp_path / "rec")]) == 2
    assert "--max-queue must be at least 1" in capsys.readouterr().err
    assert not (tmp_path / "rec").exists()  # no recorder was created
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == handlers
    assert threading.active_count() == threads


# -- across processes on udp_multicast (loopback only) ------------------------------------

#: A port of this test session: loopback multicast is shared by every process on the
#: machine, so a second checkout running these tests at the same time must not be heard.
PORT = 20000 + (os.getpid() * 7919 + time.time_ns() // 10**9) % 40000


def _bus(group: str) -> list[str]:
    # One group per test, so parallel test workers never hear each other.
    return ["--bus", f"udp_multicast:{group}", "--bus-option", "loopback=true",
            "--bus-option", f"port={PORT}"]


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
    group = "239.74.163.21"
    run = _start_run(tmp_path, group, "--once", "--status-interval-s", "0.2")
    _wait_listening(run)
    # python-can's logger on the same bus writes the BLF of the ride.
    rx = open_bus(f"udp_multicast:{group}", {"loopback": True, "port": PORT})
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


# -- issue 14 item 4: the two-process pair of the help texts works ---------------------------

def _help_pair(capsys) -> tuple[list[str], list[str]]:
    """The run and simulate commands of ``onboard run --help``'s two-shell example."""
    import shlex

    with pytest.raises(SystemExit):
        main(["onboard", "run", "--help"])
    lines = capsys.readouterr().out.splitlines()
    i = next(k for k, line in enumerate(lines) if "second shell" in line)
    run_line = lines[i - 1].strip()
    sim_line = lines[i + 1].strip().lstrip("# ")
    assert run_line.startswith("motoprofile onboard run ")
    assert sim_line.startswith("motoprofile onboard simulate ")
    return shlex.split(run_line)[1:], shlex.split(sim_line)[1:]


@pytest.mark.slow
def test_the_help_s_two_shell_pair_classifies_frames(tmp_path: Path, capsys) -> None:
    run_argv, sim_argv = _help_pair(capsys)
    assert "virtual" not in " ".join(run_argv + sim_argv)
    # One multicast group per test, so parallel tests on this machine never hear each other.
    group = "239.74.163.23"
    run_argv = [a.replace("239.74.163.2", group) for a in run_argv]
    sim_argv = [a.replace("239.74.163.2", group) for a in sim_argv]
    log = open(tmp_path / "run.err", "w")
    run_argv += ["--bus-option", f"port={PORT}"]
    sim_argv += ["--bus-option", f"port={PORT}"]
    run = subprocess.Popen([*MOTOPROFILE, *run_argv, "--spool", str(tmp_path / "spool"),
                            "--no-record", "--json", "--status-interval-s", "0.2"],
                           stdout=subprocess.PIPE, stderr=log, text=True, cwd=tmp_path)
    log.close()
    end = time.monotonic() + 60
    while "bus connected" not in (tmp_path / "run.err").read_text():
        assert time.monotonic() < end and run.poll() is None, (tmp_path / "run.err").read_text()
        time.sleep(0.05)
    sim = subprocess.run([*MOTOPROFILE, *sim_argv, "--leg", "120:C:10", "--json"],
                         capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert sim.returncode == 0, sim.stderr
    out, _ = run.communicate(timeout=60)
    assert run.returncode == 0, (tmp_path / "run.err").read_text()
    doc = json.loads(out)
    assert doc["frames"] > 0 and doc["end_reasons"] == ["ignition_off"]
    classes = _classes(read_classified_log(doc["spooled"][0]))
    assert "C" in classes, classes


def test_simulate_on_a_virtual_bus_nobody_hears_says_what_to_use(capsys) -> None:
    # The old help's pair: simulate --bus virtual:demo in one shell sent into the void.
    assert main(["onboard", "simulate", "--bus", "virtual:nobody-here", "--leg", "50:C:8"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "udp_multicast" in err and "loopback" in err


@pytest.mark.timeout(120)
def test_run_on_a_silent_virtual_bus_says_why(tmp_path: Path) -> None:
    err_path = tmp_path / "run.err"
    with open(err_path, "w") as err_file:
        proc = subprocess.Popen([*MOTOPROFILE, "onboard", "run", "--bus", "virtual:lonely",
                                 "--signal-timeout-s", "1", "--no-record", "--spool",
                                 str(tmp_path / "spool"), "--quiet"],
                                stdout=subprocess.DEVNULL, stderr=err_file)
    end = time.monotonic() + 90
    while "no frame on the bus" not in err_path.read_text() and time.monotonic() < end:
        time.sleep(0.1)
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=30)
    err = err_path.read_text()
    assert "no frame on the bus after 1 s" in err and "inside one process" in err, err


# -- issue 14 item 8: a bus that can never open is one line ---------------------------------

@pytest.mark.timeout(120)
def test_socketcan_that_cannot_open_is_one_line_not_a_retry_loop(tmp_path: Path) -> None:
    # This kernel (like most CI kernels) has no AF_CAN: main retried Errno 97 for ever.
    # With AF_CAN but no can0 it is "no such device": one line too.
    done = subprocess.run([*MOTOPROFILE, "onboard", "run", "--bus", "socketcan:mp-none0",
                           "--once", "--no-record", "--spool", str(tmp_path / "spool")],
                          capture_output=True, text=True, timeout=90)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert "no SocketCAN" in lines[0] or "no CAN interface" in lines[0], lines[0]


@pytest.mark.parametrize(("error", "says"), [
    (OSError("pcanbasic library not found."), "driver for virtual is missing"),
    (OSError(19, "No such device"), "cannot open (No such device)"),
    (TypeError("__init__() missing 2 required positional arguments: 'host' and 'port'"),
     "--bus-option keywords"),
    (NameError("name 'canGetNumberOfChannels' is not defined"), "driver"),
], ids=["no-library", "no-device", "missing-options", "broken-driver"])
def test_permanent_open_failures_are_one_line(tmp_path: Path, capsys, monkeypatch, error,
                                              says) -> None:
    def fail(**_kw):
        logging.getLogger("can.test").warning("python-can would have printed this")
        raise error

    monkeypatch.setattr(can, "Bus", fail)
    assert main(["onboard", "run", "--bus", "virtual:x", "--once", "--no-record",
                 "--spool", str(tmp_path / "spool")]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("motoprofile: error: --bus virtual:x"), err
    assert says in lines[0], lines[0]


def test_a_bus_that_is_down_is_retried_visibly(tmp_path: Path, capsys, monkeypatch) -> None:
    import errno

    ride = scenario_ride(default_vehicle(), [Leg(100, "C", 10.0)], seed=9)
    from onboard.can.dbc import load_dbc

    frames = ride_frames(ride, load_dbc(DEMO_DBC), start_s=1777624200.0)
    real = can.Bus
    attempts = []

    def down_twice(**kw):
        if kw.get("preserve_timestamps"):  # the sender of this test
            return real(**kw)
        attempts.append(kw)
        if len(attempts) <= 2:
            raise OSError(errno.ENETDOWN, "Network is down")
        return real(**kw)

    monkeypatch.setattr(can, "Bus", down_twice)
    _send_when_listened("run-down", frames)
    assert main(["onboard", "run", "--bus", "virtual:run-down", "--once", "--no-record",
                 "--spool", str(tmp_path / "spool"), "--json", "--status-interval-s",
                 "0.05"]) == 0
    captured = capsys.readouterr()
    assert "Network is down); retrying with backoff" in captured.err
    doc = json.loads(captured.out)
    assert len(attempts) == 3 and doc["reconnects"] == 1  # the retry is counted and shown
    assert doc["end_reasons"] == ["ignition_off"]


def test_run_refuses_a_bad_vehicle_id_and_a_file_as_spool(tmp_path: Path, capsys) -> None:
    # Issue 15 item 14: "../../x" was accepted here and refused only by the fleet.
    assert main(["onboard", "run", "--bus", "virtual:x", "--vehicle-id", "../../x",
                 "--spool", str(tmp_path / "spool")]) == 2
    assert "--vehicle-id" in capsys.readouterr().err
    (tmp_path / "file").write_text("x")
    assert main(["onboard", "run", "--bus", "virtual:x", "--spool", str(tmp_path / "file")]) == 2
    err = capsys.readouterr().err
    assert "--spool" in err and "is a file" in err

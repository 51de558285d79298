"""SocketCAN on a real kernel (vcan0): filters, kernel time stamps, error frames,
the interface going down and up, a sender at full rate, and the live CLI end to end.

Every test skips with the kernel's reason where there is no AF_CAN (these
machines); ``../shared/tools/vcan-vm`` runs them on a kernel that has it
(``.ci/vcan.sh``). The VM's CPU is emulated: the tests wait for events, never
for a time, and keep the loads small.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import can
import numpy as np
import pytest

from onboard.can.bus import af_can_available, can_filters_for, open_bus
from onboard.can.bus_reader import BusReader
from onboard.can.pycan_adapter import SocketcanRxBus

pytestmark = pytest.mark.socketcan

_OK, _WHY = af_can_available()
_SKIP = pytest.mark.skipif(not _OK, reason=f"SocketCAN not available: {_WHY} "
                                           "(run inside ../shared/tools/vcan-vm)")
BUS = "socketcan:vcan0"
# Waits for events inside the emulated VM: generous, never a pass/fail timing.
WAIT_S = 120.0


def wait_for(cond, timeout_s: float = WAIT_S) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.02)
    return cond()


def drain(reader: BusReader, n: int, timeout_s: float = WAIT_S) -> list[can.Message]:
    """Frames from the reader's queue until ``n`` arrived (as python-can messages)."""
    got: list[can.Message] = []
    end = time.monotonic() + timeout_s
    while len(got) < n and time.monotonic() < end:
        try:
            got.append(reader._queue.get(timeout=0.1))
        except Exception:
            continue
    return got


def std(i: int, payload: bytes = b"\x00" * 8, ts: float = 0.0) -> can.Message:
    return can.Message(arbitration_id=i, data=payload, is_extended_id=False, timestamp=ts)


def ip_link(state: str) -> None:
    subprocess.run(["ip", "link", "set", "vcan0", state], check=True)


@_SKIP
def test_open_vcan0_with_a_large_receive_buffer() -> None:
    with open_bus(BUS) as bus:
        assert isinstance(bus, SocketcanRxBus)
        # The kernel doubles the figure asked for (its overhead); as root in
        # the VM SO_RCVBUFFORCE is not capped by rmem_max (212992 there).
        assert bus.rcvbuf_bytes >= 8 * 2**20
    with open_bus(BUS, {"rcvbuf_bytes": 0}) as small:
        assert isinstance(small, SocketcanRxBus)
        assert small.rcvbuf_bytes < 8 * 2**20  # the option reaches the kernel


@_SKIP
def test_kernel_filters_pass_only_the_mapped_ids(demo_db, demo_map) -> None:
    filters = can_filters_for(demo_db, demo_map)
    mapped = {(f["can_id"], f["extended"]) for f in filters}
    # The demo map needs WheelSpeed, Suspension, Imu, Gnss and the extended VehicleStatus.
    assert mapped == {(0x100, False), (0x120, False), (0x130, False), (0x200, False),
                      (0x18FF0100, True)}
    reader = BusReader(lambda: open_bus(BUS, {"can_filters": filters})).start()
    try:
        assert reader.wait_connected(WAIT_S)
        with open_bus(BUS) as tx:
            sent = [std(0x555), std(0x100), std(0x7FF), std(0x120), std(0x121),
                    can.Message(arbitration_id=0x100, is_extended_id=True, data=b"\x01"),
                    std(0x130), std(0x200), std(0x000),
                    can.Message(arbitration_id=0x18FF0100, is_extended_id=True, data=b"\x02"),
                    can.Message(arbitration_id=0x08FF0100, is_extended_id=True, data=b"\x03")]
            for m in sent:
                tx.send(m)
            tx.send(std(0x130, b"\xff"))  # the last one: everything before it has arrived
            got = drain(reader, 6)
            assert wait_for(lambda: reader.received >= 6)
    finally:
        reader.stop()
    assert [(m.arbitration_id, m.is_extended_id) for m in got] == [
        (0x100, False), (0x120, False), (0x130, False), (0x200, False),
        (0x18FF0100, True), (0x130, False)]
    assert reader.received == 6  # nothing else reached the socket


@_SKIP
def test_frames_carry_the_kernels_reception_time() -> None:
    reader = BusReader(lambda: open_bus(BUS)).start()
    try:
        assert reader.wait_connected(WAIT_S)
        with open_bus(BUS) as tx:
            before = time.time()
            for i in range(50):
                tx.send(std(0x100 + i, ts=1.0))  # the sender's own stamp is not used
            got = drain(reader, 50)
            after = time.time()
    finally:
        reader.stop()
    t = np.array([m.timestamp for m in got])
    assert t.size == 50
    # SO_TIMESTAMPNS is CLOCK_REALTIME at reception: within the wall-clock
    # interval of sending, and in order (vcan delivers in sending order).
    assert np.all(t >= before) and np.all(t <= after)
    assert np.all(np.diff(t) >= 0.0)


@_SKIP
def test_error_frames_are_received_and_counted() -> None:
    reader = BusReader(lambda: open_bus(BUS)).start()
    try:
        assert reader.wait_connected(WAIT_S)
        with open_bus(BUS) as tx:
            tx.send(std(0x100))
            # CAN_ERR_BUSOFF (0x40) and CAN_ERR_CRTL (0x04, data[1] = 0x04: rx error passive),
            # as a controller reports them (linux/can/error.h).
            tx.send(can.Message(arbitration_id=0x40, is_error_frame=True, data=bytes(8),
                                is_extended_id=False))
            tx.send(can.Message(arbitration_id=0x04, is_error_frame=True,
                                data=bytes([0, 0x04, 0, 0, 0, 0, 0, 0]), is_extended_id=False))
            tx.send(std(0x101))
            got = drain(reader, 4)
    finally:
        reader.stop()
    assert [m.is_error_frame for m in got] == [False, True, True, False]
    assert [m.arbitration_id for m in got] == [0x100, 0x40, 0x04, 0x101]
    assert reader.error_frames == 2 and reader.received == 4


@_SKIP
def test_interface_down_and_up_reconnects_with_backoff() -> None:
    reader = BusReader(lambda: open_bus(BUS), backoff_s=(0.05, 0.4)).start()
    try:
        assert reader.wait_connected(WAIT_S)
        tx = open_bus(BUS)
        try:
            tx.send(std(0x100, b"\x01"))
            assert [m.data[0] for m in drain(reader, 1)] == [1]
            ip_link("down")
            try:
                # The open socket reports ENETDOWN; reopening is refused while down.
                assert wait_for(lambda: reader.state == "reconnecting")
                attempts = reader.open_attempts
                assert wait_for(lambda: reader.open_attempts >= attempts + 3)
                assert reader.state == "reconnecting"
                assert "down" in reader.last_error
            finally:
                ip_link("up")
            assert reader.wait_connected(WAIT_S)
            assert reader.state == "connected" and reader.reconnects >= 1
            assert reader.bus_errors >= 1
            tx.shutdown()
            tx = open_bus(BUS)  # the sender's socket also saw the interface go away
            for i in range(2, 12):
                tx.send(std(0x100, bytes([i])))
            got = drain(reader, 10)
        finally:
            tx.shutdown()
    finally:
        reader.stop()
    assert [m.data[0] for m in got] == list(range(2, 12))


N_BURST = 5000


@_SKIP
def test_full_rate_sender_loses_no_frame() -> None:
    reader = BusReader(lambda: open_bus(BUS)).start()
    try:
        assert reader.wait_connected(WAIT_S)
        with open_bus(BUS) as tx:
            for i in range(N_BURST):  # back to back, no pacing
                tx.send(std(0x100 + i % 3, i.to_bytes(4, "big") * 2))
            got = drain(reader, N_BURST)
    finally:
        reader.stop()
    seq = [int.from_bytes(bytes(m.data[:4]), "big") for m in got]
    assert seq == list(range(N_BURST))
    assert reader.kernel_dropped == 0 and reader.dropped == 0


@_SKIP
def test_a_reader_that_falls_behind_counts_the_kernels_drops() -> None:
    # A buffer of the kernel's minimum (a few frames) that nobody reads while
    # 2000 frames arrive: the kernel drops most, and says how many.
    with open_bus(BUS, {"rcvbuf_bytes": 0}) as rx, open_bus(BUS) as tx:
        assert isinstance(rx, SocketcanRxBus)
        for i in range(2000):
            tx.send(std(0x100, i.to_bytes(2, "big") * 4))
        kept = []
        while (m := rx.recv(0.5)) is not None:
            kept.append(m)
        # The count rides on the next frame the kernel queues.
        tx.send(std(0x101))
        last = rx.recv(WAIT_S)
        assert last is not None and last.arbitration_id == 0x101
        assert 0 < len(kept) < 2000
        assert len(kept) + rx.kernel_dropped == 2000
    # The reader adds the kernel's drops to its own. Its socket fills (and
    # drops) while the reader thread still waits to be let in.
    rx_bus = open_bus(BUS, {"rcvbuf_bytes": 0})
    gate = threading.Event()

    def open_fn() -> can.BusABC:
        gate.wait()
        return rx_bus

    reader = BusReader(open_fn).start()
    got: list[can.Message] = []
    markers = 0
    try:
        with open_bus(BUS) as tx:
            for _ in range(2000):
                tx.send(std(0x100))
            gate.set()
            # Markers until one arrives: a marker sent while the buffer is
            # still full is dropped too, and counted on the next one.
            while markers < 50 and not (got and got[-1].arbitration_id == 0x101):
                tx.send(std(0x101))
                markers += 1
                end = time.monotonic() + 10.0
                while time.monotonic() < end and not (got and got[-1].arbitration_id == 0x101):
                    try:
                        got.append(reader._queue.get(timeout=0.1))
                    except Exception:
                        continue
    finally:
        reader.stop()
    assert got and got[-1].arbitration_id == 0x101
    # Every frame sent is either received or counted as dropped by the kernel.
    assert reader.received + reader.kernel_dropped == 2000 + markers
    assert reader.kernel_dropped > 0 and reader.queue_dropped == 0
    assert reader.dropped == reader.kernel_dropped


# ---------------------------------------------------------------- end to end

def _motoprofile(*args: str) -> list[str]:
    return [sys.executable, "-m", "motoprofile", *args]


def _filters_listed(ids: tuple[int, ...]) -> bool:
    """Whether the kernel lists receivers for all ``ids`` on vcan0 (any of its lists)."""
    lists = sorted(Path("/proc/net/can").glob("rcvlist_*"))
    if not lists:
        return True  # no procfs view: cannot tell, go on
    text = "".join(f.read_text() for f in lists)
    return all(re.search(rf"vcan0\s+0*{i:03x}\s", text) for i in ids)


@_SKIP
@pytest.mark.slow
def test_simulate_and_run_on_vcan0_equal_classify_of_the_recording(tmp_path: Path) -> None:
    from motoprofile.cli import main
    from onboard.classified_log import read_classified_log
    from onboard.spool import Spool

    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    run = subprocess.Popen(
        _motoprofile("onboard", "run", "--bus", BUS, "--once", "--only-mapped-ids",
                     "--spool", str(tmp_path / "spool"), "--record", str(tmp_path / "rec"),
                     "--vehicle-id", "vcan-e2e", "--quiet", "--json"),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        # The runner is listening once its kernel filters are on vcan0.
        assert wait_for(lambda: _filters_listed((0x100, 0x120, 0x130)) or
                        run.poll() is not None, 600.0)
        assert run.poll() is None, run.stderr.read() if run.stderr else ""
        # Real time: socketcan stamps frames on reception, so a faster
        # playback would compress the ride's time axis.
        sim = subprocess.run(
            _motoprofile("onboard", "simulate", "--bus", BUS, "--leg", "250:C:12:60",
                         "--seed", "5", "--json"),
            capture_output=True, text=True, env=env, timeout=900)
        assert sim.returncode == 0, sim.stderr
        out, err = run.communicate(timeout=600)
    finally:
        if run.poll() is None:
            run.kill()
            run.communicate()
    assert run.returncode == 0, err
    summary = json.loads(out)
    sent = json.loads(sim.stdout)["sent"]
    assert summary["end_reasons"] == ["ignition_off"] and len(summary["spooled"]) == 1
    # The ride ends at the first "ignition off": the rest of that second may be unread.
    assert summary["dropped"] == 0 and 0.99 * sent <= summary["frames"] <= sent
    live = Spool(tmp_path / "spool").load(Path(summary["spooled"][0]))

    assert len(summary["recordings"]) >= 1
    ref_path = tmp_path / "ref.classified.json"
    # In this process: one interpreter start less in the slow VM.
    assert main(["onboard", "classify", str(tmp_path / "rec"), "-o", str(ref_path),
                 "--json"]) == 0
    ref = read_classified_log(ref_path)
    a = [s.road_class for s in live.seconds]
    b = [s.road_class for s in ref.seconds]
    assert len(a) == len(b) and len(a) >= 20
    same = sum(x == y for x, y in zip(a, b, strict=True))
    assert same >= 0.99 * len(a), (same, len(a))

"""Live buses: the reader thread, drops, bus loss, loopback multicast, SocketCAN, the loop."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import can
import msgpack  # noqa: F401  python-can's udp_multicast needs it: a hard dependency, never skipped
import numpy as np
import pytest

from onboard.can.bus import af_can_available, open_bus, parse_bus_spec
from onboard.can.bus_reader import BusReader
from onboard.can.frames import messages_from_frames
from onboard.can.mcap_format import McapRecorder, read_recording
from onboard.can.runner import LiveRunner
from onboard.can.session import RideSession
from onboard.errors import ConfigError
from onboard.spool import Spool


def wait_for(cond, timeout_s: float = 10.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.01)
    return cond()


def drain(reader: BusReader, n: int, timeout_s: float = 10.0):
    got = []
    end = time.monotonic() + timeout_s
    while sum(len(b) for b in got) < n and time.monotonic() < end:
        got.append(reader.get_batch(timeout_s=0.1))
    return got


def test_bus_specs() -> None:
    assert parse_bus_spec("socketcan:can0") == ("socketcan", "can0")
    assert parse_bus_spec("virtual") == ("virtual", None)
    with pytest.raises(ConfigError, match="unknown python-can interface"):
        parse_bus_spec("nosuchbus:0")
    with pytest.raises(ConfigError, match="udp_multicast only"):
        open_bus("virtual:x", {"loopback": True})


def test_reader_gets_every_frame_from_a_virtual_bus(short_frames) -> None:
    msgs = messages_from_frames(short_frames.select(np.arange(2000)))
    reader = BusReader(lambda: can.Bus(interface="virtual", channel="t-every")).start()
    assert reader.wait_connected(5.0)
    with can.Bus(interface="virtual", channel="t-every", preserve_timestamps=True) as tx:
        for m in msgs:
            tx.send(m)
        got = drain(reader, len(msgs))
    reader.stop()
    data = np.concatenate([b.data for b in got if len(b)])
    np.testing.assert_array_equal(data, short_frames.data[:2000])
    t = np.concatenate([b.t_s for b in got if len(b)])
    np.testing.assert_array_equal(t, short_frames.t_s[:2000])  # the sender's bus time
    assert reader.dropped == 0 and reader.received == 2000


def test_full_queue_drops_and_counts_never_blocks() -> None:
    reader = BusReader(lambda: can.Bus(interface="virtual", channel="t-drop"),
                       max_queue=10).start()
    assert reader.wait_connected(5.0)
    with can.Bus(interface="virtual", channel="t-drop") as tx:
        for i in range(100):
            tx.send(can.Message(arbitration_id=i, data=b"\x01"))
        assert wait_for(lambda: reader.received == 100)
    assert reader.dropped == 90
    batch = reader.get_batch(timeout_s=0.5)
    assert len(batch) == 10 and batch.arbitration_id.tolist() == list(range(10))
    reader.stop()


class FlakyBus(can.BusABC):
    """Sends ``n`` frames, then fails like an unplugged adapter (OSError)."""

    def __init__(self, n: int, start: int) -> None:
        super().__init__(channel="flaky")
        self.n, self.k, self.start = n, 0, start

    def _recv_internal(self, timeout):
        if self.k >= self.n:
            raise OSError(100, "Network is down")
        self.k += 1
        return can.Message(arbitration_id=self.start + self.k, data=b"\x00"), False

    def send(self, msg, timeout=None):
        raise can.CanOperationError("read-only")


def test_lost_bus_is_reopened_with_backoff() -> None:
    attempts = []

    def open_fn():
        attempts.append(time.monotonic())
        if len(attempts) in (2, 3):
            raise OSError(19, "No such device")  # the adapter is away for a while
        return FlakyBus(5, 100 * len(attempts))

    reader = BusReader(open_fn, backoff_s=(0.05, 0.2)).start()
    got = drain(reader, 15, timeout_s=10.0)
    assert wait_for(lambda: len(attempts) >= 5)
    reader.stop()
    ids = np.concatenate([b.arbitration_id for b in got if len(b)]).tolist()
    assert ids[:15] == [101, 102, 103, 104, 105, 401, 402, 403, 404, 405,
                        501, 502, 503, 504, 505]
    assert reader.reconnects >= 2 and reader.bus_errors >= 2
    assert "Network is down" in reader.last_error or "No such device" in reader.last_error
    # Backoff doubles while the bus stays away: 0.05 s, then 0.1 s.
    assert attempts[2] - attempts[1] >= 0.05 and attempts[3] - attempts[2] >= 0.1


def test_udp_multicast_on_loopback_only() -> None:
    rx = open_bus("udp_multicast:239.74.163.9", {"loopback": True})
    tx = open_bus("udp_multicast:239.74.163.9", {"loopback": True})
    try:
        # The replaced socket is python-can's own attribute (python-can 4.x internals).
        sock = rx._multicast._socket
        assert sock.getsockopt(__import__("socket").IPPROTO_IP,
                               __import__("socket").IP_MULTICAST_TTL) == 0
        tx.send(can.Message(arbitration_id=0x123, data=b"abc"))
        msg = rx.recv(2.0)
        assert msg is not None and msg.arbitration_id == 0x123 and bytes(msg.data) == b"abc"
    finally:
        rx.shutdown()
        tx.shutdown()


@pytest.mark.socketcan
def test_socketcan_same_code_path() -> None:
    ok, why = af_can_available()
    if not ok:
        pytest.skip(f"SocketCAN not available: {why} (run inside ../shared/tools/vcan-vm)")
    reader = BusReader(lambda: open_bus("socketcan:vcan0")).start()
    assert reader.wait_connected(10.0)
    with open_bus("socketcan:vcan0") as tx:
        for i in range(50):
            tx.send(can.Message(arbitration_id=0x100 + i, data=bytes([i]) * 8,
                                is_extended_id=False))
        got = drain(reader, 50, timeout_s=30.0)
    reader.stop()
    ids = np.concatenate([b.arbitration_id for b in got if len(b)]).tolist()
    assert ids == [0x100 + i for i in range(50)]


def test_af_can_probe_gives_a_reason() -> None:
    ok, why = af_can_available()
    assert ok or why  # on this machine the kernel has none: the reason says so


def test_live_loop_equals_classifying_the_same_frames(tmp_path: Path, demo_db, demo_map,
                                                      vehicle, short_frames) -> None:
    ref_session = RideSession(demo_db, demo_map, vehicle, source_digest="ref")
    ref_session.push(short_frames)
    ref = ref_session.finish()

    reader = BusReader(lambda: can.Bus(interface="virtual", channel="t-loop")).start()
    assert reader.wait_connected(5.0)
    spool = Spool(tmp_path / "spool")
    rec = McapRecorder(tmp_path / "rec")

    def make(listeners):
        return RideSession(demo_db, demo_map, vehicle, listeners=listeners)

    def play() -> None:
        with can.Bus(interface="virtual", channel="t-loop", preserve_timestamps=True) as tx:
            for m in messages_from_frames(short_frames):
                tx.send(m)

    lines: list[str] = []
    runner = LiveRunner(reader, make, spool=spool, recorder=rec, once=True,
                        status=lines.append, notice=lines.append, status_interval_s=0.0)
    threading.Thread(target=play, daemon=True).start()
    result = runner.run(threading.Event())
    reader.stop()
    assert result.end_reasons == ["ignition_off"] and len(result.spooled) == 1
    log = spool.load(result.spooled[0])
    assert [r.road_class for r in log.seconds] == [r.road_class for r in ref.seconds]
    assert any("class" in line and "frames/s" in line for line in lines)
    assert any("spooled" in line for line in lines)
    # The recording holds the frames the loop classified.
    back = read_recording(rec.files)
    assert len(back.frames) >= result.frames - 5


def test_missing_signal_is_named_after_the_timeout(demo_db, demo_map, vehicle,
                                                   short_frames) -> None:
    no_susp = short_frames.select(short_frames.arbitration_id != 0x120)
    reader = BusReader(lambda: can.Bus(interface="virtual", channel="t-miss")).start()
    assert reader.wait_connected(5.0)
    notes: list[str] = []
    runner = LiveRunner(reader, lambda ls: RideSession(demo_db, demo_map, vehicle),
                        spool=None, signal_timeout_s=0.3, notice=notes.append)
    stop = threading.Event()
    with can.Bus(interface="virtual", channel="t-miss", preserve_timestamps=True) as tx:
        for m in messages_from_frames(no_susp.select(np.arange(3000))):
            tx.send(m)
        t = threading.Thread(target=runner.run, args=(stop,), daemon=True)
        t.start()
        assert wait_for(lambda: any("susp_front_m" in n for n in notes), 10.0)
        assert "waiting for susp_front_m" in runner.status_text()
        stop.set()
        t.join(10.0)
    reader.stop()
    note = next(n for n in notes if "susp_front_m" in n)
    assert "Suspension" in note and "0x120" in note and "FrontTravel" in note

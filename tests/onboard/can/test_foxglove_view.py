"""The live view over the Foxglove WebSocket protocol, and ``/signals`` that Foxglove plots.

Issue 18 item 5: "onboard run --foxglove [PORT] serves the live signals
(speed, travel, lean, class, curves) over the Foxglove WebSocket protocol
with the foxglove-sdk package ...; test it with a WebSocket client in the
test suite. And the MCAP recording's decoded quantities must be plottable in
Foxglove's Plot panel (today /signals packs about 30 s of samples per
message): one message per sample time, or a documented schema Foxglove plots."

The client here speaks the protocol as Foxglove does
(https://github.com/foxglove/ws-protocol, subprotocol foxglove.sdk.v1):
JSON ``serverInfo`` and ``advertise``, a JSON ``subscribe``, then binary
message data frames: opcode 0x01, uint32 subscription id, uint64 log time
(ns), the payload.
"""

from __future__ import annotations

import json
import socket
import struct
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from onboard.can.mcap_format import TOPIC_SIGNALS, McapRecorder
from onboard.can.runner import RecorderListener
from onboard.can.session import RideSession, SessionListener
from onboard.classified_log import second_to_json
from onboard.signals import CANONICAL

SUBPROTOCOL = "foxglove.sdk.v1"


class Collector(SessionListener):
    """The session's own output, to compare with what the client receives."""

    def __init__(self) -> None:
        self.samples: list[tuple[float, dict]] = []
        self.seconds: list[dict] = []

    def on_signals(self, chunk) -> None:
        for k in range(chunk.n_samples):
            self.samples.append((chunk.t0_s + k / chunk.fs_hz,
                                 {q: float(chunk.channel(q)[k]) for q in CANONICAL}))

    def on_second(self, ride_start_s, record) -> None:
        self.seconds.append(second_to_json(record))


def test_mcap_signals_are_one_message_per_sample(tmp_path: Path, demo_db, demo_map, vehicle,
                                                 short_frames) -> None:
    rec = McapRecorder(tmp_path / "rec")
    seen = Collector()
    session = RideSession(demo_db, demo_map, vehicle, source_digest="d",
                          listeners=[RecorderListener(rec), seen])
    session.push(short_frames)
    session.finish()
    rec.stop()
    with open(rec.files[0], "rb") as fh:
        reader = make_reader(fh)
        got = [(schema, msg) for schema, _c, msg in reader.iter_messages(topics=[TOPIC_SIGNALS])]
    assert len(got) == len(seen.samples) > 5000
    schema = got[0][0]
    assert schema.name == "motoprofile.signal-sample/1" and schema.encoding == "jsonschema"
    props = json.loads(schema.data)["properties"]
    # Foxglove's Plot panel plots a numeric field of a JSON message: every quantity is one.
    for q in CANONICAL:
        assert props[q]["type"] == ["number", "null"]
    times = np.array([m.log_time for _s, m in got], dtype=np.int64)
    steps = np.diff(times)
    assert np.all(steps > 0)
    # 200 Hz: 5 ms steps (a multiple where the grid has a hole), to the float64
    # resolution of the chunk's start time (0.24 us at Unix time).
    assert np.median(steps) == 5_000_000
    assert np.all(np.abs(steps - 5_000_000 * np.round(steps / 5_000_000)) < 500)
    for (t, values), (_s, msg) in zip(seen.samples[::500], got[::500], strict=True):
        doc = json.loads(msg.data)
        assert abs(msg.log_time - t * 1e9) < 500
        for q in CANONICAL:
            want = values[q]
            assert (doc[q] is None) if np.isnan(want) else doc[q] == pytest.approx(want)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Client:
    """A Foxglove WebSocket client in a thread: subscribes to ``topics`` and keeps
    (topic, log time ns, message) of every message."""

    def __init__(self, port: int, topics: tuple[str, ...]) -> None:
        self.port = port
        self.topics = topics
        self.advertised: dict[str, dict] = {}
        self.messages: list[tuple[str, int, dict]] = []
        self.subscribed = threading.Event()
        self.stop = threading.Event()
        self.error: BaseException | None = None
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        from websockets.sync.client import connect

        try:
            end = time.monotonic() + 30
            while True:
                try:
                    ws = connect(f"ws://127.0.0.1:{self.port}", subprotocols=[SUBPROTOCOL],
                                 open_timeout=2)
                    break
                except OSError:
                    if time.monotonic() > end:
                        raise
                    time.sleep(0.05)
            with ws:
                by_sub: dict[int, str] = {}
                while len(self.advertised) < len(self.topics) and time.monotonic() < end:
                    msg = json.loads(ws.recv(timeout=5))
                    if msg.get("op") == "advertise":
                        for c in msg["channels"]:
                            self.advertised[c["topic"]] = c
                subs = []
                for k, topic in enumerate(self.topics):
                    subs.append({"id": k + 1, "channelId": self.advertised[topic]["id"]})
                    by_sub[k + 1] = topic
                ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                time.sleep(0.3)  # the server applies the subscription
                self.subscribed.set()
                while not self.stop.is_set():
                    try:
                        data = ws.recv(timeout=0.2)
                    except TimeoutError:
                        continue
                    except Exception:  # the server stopped
                        return
                    if isinstance(data, bytes) and data[0] == 0x01:
                        _op, sub, t_ns = struct.unpack_from("<BIQ", data)
                        self.messages.append((by_sub[sub], t_ns, json.loads(data[13:])))
        except BaseException as exc:  # reported by the test
            self.error = exc
            self.subscribed.set()

    def of(self, topic: str) -> list[tuple[int, dict]]:
        return [(t, m) for tp, t, m in self.messages if tp == topic]


def test_the_view_serves_signals_and_classes_to_a_websocket_client(demo_db, demo_map,
                                                                   vehicle,
                                                                   short_frames) -> None:
    pytest.importorskip("foxglove", reason="the live view needs the foxglove extra")
    pytest.importorskip("websockets")
    from onboard.can.foxglove_view import FoxgloveView

    view = FoxgloveView(port=0, host="127.0.0.1")
    client = Client(view.port, ("/signals", "/classes", "/curves"))
    try:
        assert client.subscribed.wait(30) and client.error is None, client.error
        assert {c["schemaName"] for c in client.advertised.values()} >= {
            "motoprofile.signal-sample/1", "motoprofile.second/1", "motoprofile.curve/1"}
        assert client.advertised["/signals"]["encoding"] == "json"
        seen = Collector()
        session = RideSession(demo_db, demo_map, vehicle, source_digest="d",
                              listeners=[view, seen])
        for k in range(0, len(short_frames), 4000):
            session.push(short_frames.select(np.arange(k, min(k + 4000, len(short_frames)))))
        log = session.finish()
        end = time.monotonic() + 20
        while len(client.of("/classes")) < len(log.seconds) and time.monotonic() < end:
            time.sleep(0.05)
    finally:
        client.stop.set()
        view.stop()
        client.thread.join(5)
    signals = client.of("/signals")
    assert len(signals) == len(seen.samples)
    for (t, values), (t_ns, doc) in zip(seen.samples[::400], signals[::400], strict=True):
        assert abs(t_ns - t * 1e9) < 500
        for q in CANONICAL:
            want = values[q]
            assert (doc[q] is None) if np.isnan(want) else doc[q] == pytest.approx(want)
    classes = [m for _t, m in client.of("/classes")]
    assert classes == json.loads(json.dumps(seen.seconds))
    assert len(client.of("/curves")) == len(log.curves) >= 1


def test_onboard_run_foxglove_serves_the_ride(tmp_path: Path) -> None:
    pytest.importorskip("foxglove", reason="the live view needs the foxglove extra")
    pytest.importorskip("websockets")
    import can
    from can.interfaces import virtual

    from motoprofile.cli import main
    from onboard.can.dbc import DEMO_DBC, load_dbc
    from onboard.can.frames import messages_from_frames
    from onboard.can.synth import ride_frames
    from onboard.simulation.ride import Leg, scenario_ride
    from onboard.vehicle import default_vehicle

    port = _free_port()
    ride = scenario_ride(default_vehicle(), [Leg(150, "C", 10.0)], seed=4)
    frames = ride_frames(ride, load_dbc(DEMO_DBC), start_s=1777624200.0)
    client = Client(port, ("/signals", "/classes"))

    def play() -> None:
        end = time.monotonic() + 30
        while not virtual.channels.get("fox-run") and time.monotonic() < end:
            time.sleep(0.01)
        client.subscribed.wait(30)
        # At 5x the ride's own pace, not as fast as the loop runs: the view drops
        # what a slow client has not read (by design), and under load an unpaced
        # burst of 11,600 frames left the client only the first seconds' classes.
        t0, w0 = float(frames.t_s[0]), time.monotonic()
        with can.Bus(interface="virtual", channel="fox-run", preserve_timestamps=True) as tx:
            for m in messages_from_frames(frames):
                ahead = (m.timestamp - t0) / 5.0 - (time.monotonic() - w0)
                if ahead > 0.005:
                    time.sleep(ahead)
                tx.send(m)

    threading.Thread(target=play, daemon=True).start()
    try:
        assert main(["onboard", "run", "--bus", "virtual:fox-run", "--once", "--spool",
                     str(tmp_path / "spool"), "--no-record", "--quiet", "--foxglove",
                     str(port), "--foxglove-host", "127.0.0.1"]) == 0
    finally:
        client.stop.set()
        client.thread.join(5)
    assert client.error is None, client.error
    classes = [m["class"] for _t, m in client.of("/classes")]
    assert "C" in classes
    assert len(client.of("/signals")) > 20 * 200  # a 15 s ride at 200 Hz, and more


def test_a_port_in_use_is_one_clear_error() -> None:
    pytest.importorskip("foxglove", reason="the live view needs the foxglove extra")
    from onboard.can.foxglove_view import FoxgloveView
    from onboard.errors import ConfigError

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        with pytest.raises(ConfigError, match=r"cannot listen on 127\.0\.0\.1"):
            FoxgloveView(port=s.getsockname()[1], host="127.0.0.1")

"""The live onboard loop: bus reader -> ride session -> recorder, status line and spool.

:class:`LiveRunner` takes frames from a :class:`onboard.can.bus_reader.BusReader`
(which never waits for it), pushes them into a
:class:`onboard.can.session.RideSession` whose listeners record MCAP
(:class:`RecorderListener`), and at the end of a ride (ignition off, a long
standstill, or a stop request such as Ctrl-C/SIGTERM) writes the classified
log into the spool (:class:`onboard.spool.Spool`), the seam to the
uploader. A log in which the bike never moved is not spooled. After a ride
the loop goes on with a new session unless ``once`` is set.

The status line (:meth:`LiveRunner.status_text`) shows the bus state, frames
per second, dropped and rejected frames, the last speed and class, whether
the bike is in a curve, and any needed signal still missing after
``signal_timeout_s``. A bus that is open but has sent no frame at all after
``signal_timeout_s`` is named once (with ``silent_hint``, e.g. why a
``virtual`` bus in this process cannot hear another process).

Imports the standard library and :mod:`onboard` modules below it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from onboard.can.bus_reader import BusReader
from onboard.can.dbc import SignalMap
from onboard.can.frames import FrameBatch
from onboard.can.mcap_format import McapRecorder
from onboard.can.session import RideSession, SessionListener
from onboard.classified_log import ClassifiedLog, SecondRecord, curve_to_json, second_to_json
from onboard.curves import Curve
from onboard.signals import CANONICAL, UniformSignals
from onboard.spool import Spool

__all__ = ["LiveRunner", "RecorderListener", "RunResult"]


class RecorderListener(SessionListener):
    """Feeds a :class:`McapRecorder` from a session."""

    def __init__(self, recorder: McapRecorder) -> None:
        self.recorder = recorder

    def on_frames(self, batch: FrameBatch) -> None:
        self.recorder.on_frames(batch)

    def on_signals(self, chunk: UniformSignals) -> None:
        self.recorder.on_signals(chunk.t0_s, chunk.fs_hz,
                                 {q: chunk.channel(q) for q in (*CANONICAL, *chunk.extra)})

    def on_second(self, ride_start_s: float, record: SecondRecord) -> None:
        self.recorder.on_second(ride_start_s, second_to_json(record))

    def on_curve(self, ride_start_s: float, curve: Curve) -> None:
        doc = curve_to_json(curve)
        self.recorder.on_curve(ride_start_s, {**doc, "start_s": curve.start_t_s})

    def on_gps(self, t_s: float, lat_deg: float, lon_deg: float) -> None:
        self.recorder.on_gps(t_s, lat_deg, lon_deg)


@dataclass
class RunResult:
    """What a live run did."""

    spooled: list[Path] = field(default_factory=list)
    logs: list[ClassifiedLog] = field(default_factory=list)
    rides_without_motion: int = 0
    frames: int = 0
    dropped: int = 0
    end_reasons: list[str] = field(default_factory=list)


class LiveRunner:
    """Run rides from a bus reader until stopped (or after one ride with ``once``).

    ``make_session(listeners)`` builds a fresh :class:`RideSession` (the
    recorder's listener and ``listeners``, e.g. a live view, are passed);
    ``status`` receives the status line every ``status_interval_s``
    (wall clock) and ``notice`` one-off messages (missing signals, spooled
    logs); frames are taken in batches of up to ``linger_s`` of arrivals.
    """

    def __init__(self, reader: BusReader,
                 make_session: Callable[[Sequence[SessionListener]], RideSession], *,
                 spool: Spool | None, recorder: McapRecorder | None = None, once: bool = False,
                 signal_timeout_s: float = 10.0, status: Callable[[str], None] | None = None,
                 notice: Callable[[str], None] | None = None, status_interval_s: float = 1.0,
                 linger_s: float = 0.05, on_spooled: Callable[[Path], None] | None = None,
                 clock: Callable[[], float] = time.monotonic, silent_hint: str = "",
                 listeners: Sequence[SessionListener] = ()) -> None:
        self.reader = reader
        self.silent_hint = silent_hint
        self._silent_warned = False
        self.on_spooled = on_spooled
        self.linger_s = linger_s
        self.make_session = make_session
        self.spool = spool
        self.recorder = recorder
        self.once = once
        self.signal_timeout_s = signal_timeout_s
        self.status = status
        self.notice = notice or (lambda _msg: None)
        self.status_interval_s = status_interval_s
        self._clock = clock
        self._listeners: list[SessionListener] = (
            [RecorderListener(recorder)] if recorder is not None else []) + list(listeners)
        self.session = make_session(self._listeners)
        self._session_wall0: float | None = None
        self._warned = False
        self._rate_frames = 0
        self._rate_t = clock()
        self.frames_per_s = 0.0

    def status_text(self) -> str:
        """One line: bus, rate, drops, rejections, speed, class, curve, missing signals."""
        s = self.session
        rec = s.last_record
        speed = f"{s.last_speed_mps:5.1f} m/s" if s.last_speed_mps == s.last_speed_mps else (
            "  -.- m/s")
        cls = (rec.road_class or f"- ({rec.reason})") if rec else "-"
        curve = "curve" if rec is not None and rec.curvature_1pm is not None else "straight"
        rejected = sum(v for k, v in s.counts.items() if not k.startswith("read/"))
        bus = self.reader.state if self.reader.state == "connected" else (
            f"{self.reader.state}: {self.reader.last_error}")
        missing = s.missing_quantities()
        wait = f" | waiting for {', '.join(missing)}" if missing and s.frames else ""
        return (f"bus {bus} | {self.frames_per_s:6.0f} frames/s | dropped {self.reader.dropped}"
                f" | rejected {rejected} | {speed} | class {cls} | {curve}{wait}")

    def _check_signals(self, now: float) -> None:
        s = self.session
        if self._warned or self._session_wall0 is None:
            return
        if now - self._session_wall0 < self.signal_timeout_s:
            return
        missing = [q for q in s.missing_quantities() if q in CANONICAL]
        if not missing:
            return
        self._warned = True
        if s.decoder is None or not isinstance(s.smap, SignalMap):
            return  # the live unit decodes frames: always a DBC and its signal map
        ids = {m.name: m.frame_id for m in s.decoder.decoder.db.messages}
        parts = []
        for q in missing:
            r = s.smap.ref(q)
            parts.append(f"{q} (message {r.message}, id 0x{ids[r.message]:X}, signal {r.signal})")
        self.notice(f"after {self.signal_timeout_s:g} s of frames the bus has not sent a valid "
                    f"{'; '.join(parts)}; classification waits for it: check the sensor, "
                    "--dbc and --signals")

    def _end_ride(self, result: RunResult, reason: str) -> None:
        log = self.session.finish(source_counts={})
        result.end_reasons.append(reason)
        moved = any(r.speed_mps is not None and r.speed_mps >= 2.5 for r in log.seconds)
        if moved:
            result.logs.append(log)
            if self.spool is not None:
                path = self.spool.put(log)
                result.spooled.append(path)
                self.notice(f"ride ended ({reason}): {len(log.seconds)} s classified, "
                            f"log spooled as {path}")
                if self.on_spooled is not None:
                    self.on_spooled(path)
        else:
            result.rides_without_motion += 1
            self.notice(f"ride ended ({reason}) without motion: nothing spooled")
        if self.recorder is not None:
            self.recorder.flush()
        self.session = self.make_session(self._listeners)
        self._session_wall0 = None
        self._warned = False

    def run(self, stop: threading.Event) -> RunResult:
        """Loop until ``stop`` is set (or one ride ended with ``once``)."""
        result = RunResult()
        last_status = started = self._clock()
        try:
            while not stop.is_set():
                batch = self.reader.get_batch(timeout_s=0.1, linger_s=self.linger_s)
                now = self._clock()
                if len(batch):
                    if self._session_wall0 is None:
                        self._session_wall0 = now
                    self.session.push(batch)
                    result.frames += len(batch)
                    self._rate_frames += len(batch)
                if now - self._rate_t >= 1.0:
                    self.frames_per_s = self._rate_frames / (now - self._rate_t)
                    self._rate_frames, self._rate_t = 0, now
                self._check_signals(now)
                if (not result.frames and not self._silent_warned
                        and now - started >= self.signal_timeout_s
                        and self.reader.state == "connected"):
                    self._silent_warned = True
                    self.notice(f"no frame on the bus after {self.signal_timeout_s:g} s: is the "
                                f"sender running and the bitrate right?{self.silent_hint}")
                if self.recorder is not None and not len(batch):
                    self.recorder.flush_if_due()
                if self.status and now - last_status >= self.status_interval_s:
                    self.status(self.status_text())
                    last_status = now
                if self.session.ended:
                    self._end_ride(result, self.session.ended)
                    if self.once:
                        return result
            # Stop requested: take what is queued, then close the ride.
            while True:
                batch = self.reader.get_batch(timeout_s=0.0)
                if not len(batch):
                    break
                self.session.push(batch)
                result.frames += len(batch)
            if self.session.frames:
                self._end_ride(result, "stopped")
            return result
        finally:
            result.dropped = self.reader.dropped
            if self.recorder is not None:
                self.recorder.stop()


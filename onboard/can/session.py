"""The onboard chain after the source: decode -> resample -> classify -> listeners.

:class:`RideSession` is what python-can's ``Notifier`` hands frames to in
spirit: it never reads a bus or a file itself. Push
:class:`onboard.can.frames.FrameBatch` es in arrival order; it decodes them
(:class:`onboard.can.quantities.QuantityDecoder`), checks units on the first
``unit_window_s`` of raw values (:func:`onboard.signals.check_units`),
resamples every quantity on its own time stamps
(:class:`onboard.signals.Resampler`), classifies
(:class:`onboard.pipeline.RideClassifier`) and tells its listeners
(:class:`SessionListener`: the MCAP recorder, a status line, ...) about
frames, resampled chunks, classified seconds, curves and GPS fixes. Like the
parts it is made of, any batching of the same frames gives the same log.

Counts of unusable frames (``can/...``), rejected samples (``<quantity>/...``)
and read errors of the source (``read/...``, given to :meth:`RideSession.finish`)
end up in the classified log's ``rejected_frames``.

Bus clocks that jump (a forward jump over ``max_jump_s``, or back by more than
1 s) are counted as ``can/time_jump`` and re-based, so the grid continues
after a visible gap instead of filling hours with NaN or discarding
everything until the clock catches up.

End of a ride (:attr:`RideSession.ended`): ``"ignition_off"`` when the map's
ignition signal reads its off value after having read on, ``"standstill"``
after ``standstill_end_s`` below 2.5 m/s once the bike has moved. The session
only reports it; the caller decides (``onboard run`` spools the log).

Imports numpy and :mod:`onboard` modules below it.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from collections.abc import Iterable, Mapping, Sequence
from datetime import UTC, datetime
from typing import TYPE_CHECKING, Any

import numpy as np

from onboard.can.dbc import SignalMap
from onboard.can.decode import SignalSamples
from onboard.can.frames import FrameBatch
from onboard.can.quantities import QuantityDecoder
from onboard.classified_log import ClassifiedLog, SecondRecord, make_log_id
from onboard.curves import Curve
from onboard.errors import ConfigError, SignalError
from onboard.pipeline import RideClassifier, RideSettings
from onboard.signals import (
    CANONICAL,
    GPS,
    GPS_MAX_GAP_S,
    STANDSTILL_MPS,
    Resampler,
    UniformSignals,
    check_units,
)
from onboard.vehicle import Vehicle

if TYPE_CHECKING:
    from onboard.can.mf4 import ChannelMap

__all__ = ["RideSession", "SessionListener"]

#: A clock that jumps back by more than this (s) is re-based, not waited for.
_BACK_JUMP_S = 1.0
#: Gap left in the grid where a jumping clock was re-based, s.
_REBASED_GAP_S = 1.0
#: Grid points resampled at a time (bounds memory, not results).
_PART_SAMPLES = 1 << 16


class SessionListener:
    """Receives what a :class:`RideSession` produces; override what you need."""

    def on_frames(self, batch: FrameBatch) -> None:
        """Raw frames, as pushed."""

    def on_signals(self, chunk: UniformSignals) -> None:
        """Resampled quantities, as released (``t0_s`` on the bus clock)."""

    def on_second(self, ride_start_s: float, record: SecondRecord) -> None:
        """One classified second; ``ride_start_s`` is the bus time of second 0."""

    def on_curve(self, ride_start_s: float, curve: Curve) -> None:
        """One detected curve (times from the ride start)."""

    def on_gps(self, t_s: float, lat_deg: float, lon_deg: float) -> None:
        """One position fix at bus time ``t_s``."""


class RideSession:
    """Decode, resample and classify one ride from pushed frames.

    Parameters
    ----------
    db, smap:
        The DBC (cantools database) and the signal map checked against it; or
        ``db=None`` and a :class:`onboard.can.mf4.ChannelMap` for decoded
        signals pushed with :meth:`push_samples` (a decoded-signal MF4).
    vehicle:
        The half-vehicle model of the classifier.
    fs_hz, max_gap_s:
        Resampling rate (Hz) and longest interpolated gap (s).
    vehicle_id:
        Pseudonymous id stored in the log.
    source_digest:
        Digest of the source for the log id; None: sha256 of every pushed
        frame (time stamps, ids and data), for live buses.
    settings:
        Classifier settings.
    backend:
        ``"numpy"`` or ``"cantools"`` decoding (same values).
    listeners:
        :class:`SessionListener` s, called in order.
    standstill_end_s:
        End the ride after this long below 2.5 m/s (None: never).
    max_jump_s:
        A forward clock jump longer than this is re-based (s).
    unit_window_s:
        Raw values of this much bus time are unit-checked (s).
    """

    def __init__(self, db: Any, smap: SignalMap | ChannelMap, vehicle: Vehicle, *,
                 fs_hz: float = 200.0, max_gap_s: float = 0.1, vehicle_id: str = "unknown-vehicle",
                 source_digest: str | None = None, settings: RideSettings | None = None,
                 backend: str = "numpy", listeners: Sequence[SessionListener] = (),
                 standstill_end_s: float | None = None, max_jump_s: float = 300.0,
                 unit_window_s: float = 60.0) -> None:
        self.smap = smap
        self.vehicle = vehicle
        self.fs_hz = float(fs_hz)
        self.vehicle_id = vehicle_id
        self.settings = settings or RideSettings()
        self.listeners = list(listeners)
        self.standstill_end_s = standstill_end_s
        self.max_jump_s = float(max_jump_s)
        self.unit_window_s = float(unit_window_s)
        self.decoder: QuantityDecoder | None = None
        if db is not None:
            if not isinstance(smap, SignalMap):
                raise ConfigError("a DBC decodes with a DBC signal map (message, signal), "
                                  "not an MF4 channel map")
            self.decoder = QuantityDecoder(db, smap, backend)
        names = smap.quantities
        self._resampler = Resampler(
            fs_hz=fs_hz, quantities=names,
            max_gap_s={q: GPS_MAX_GAP_S if q in GPS else max_gap_s for q in names})
        self._digest = source_digest
        self._hash = hashlib.sha256() if source_digest is None else None
        self._chain: RideClassifier | None = None
        self._t0_s: float | None = None
        self._pending: dict[str, int] = {}
        self.counts: dict[str, int] = {}
        self.frames = 0
        self.samples_seen: dict[str, int] = dict.fromkeys(names, 0)
        self.first_frame_s: float | None = None
        self.last_frame_s: float | None = None
        self._offset_s = 0.0
        self._latest_s: float | None = None
        self._unit_buf: dict[str, list[tuple[np.ndarray, np.ndarray]]] | None = {
            q: [] for q in names}
        self._ignition_on = False
        self._last_moving_s: float | None = None
        self._last_lat: tuple[float, float] | None = None
        self.ended: str | None = None
        self.last_speed_mps = math.nan
        self.last_record: SecondRecord | None = None
        self._curves_sent = 0
        self._seconds_sent = 0
        self._finished: ClassifiedLog | None = None

    # -- public ---------------------------------------------------------------------
    @property
    def ride_start_s(self) -> float | None:
        """Bus time of second 0 of the ride (the resampler's t0), once known."""
        return self._t0_s

    def missing_quantities(self) -> list[str]:
        """Mapped quantities of which no valid sample has arrived yet."""
        return [q for q, n in self.samples_seen.items() if n == 0]

    def push(self, batch: FrameBatch) -> list[SecondRecord]:
        """Process frames (in arrival order); returns the seconds classified by them."""
        if not len(batch):
            return []
        if self.decoder is None:
            raise ConfigError("this session has no DBC: push decoded samples with push_samples")
        batch = self._rebase(batch)
        if self._hash is not None:
            self._hash.update(batch.t_s.tobytes())
            self._hash.update(batch.arbitration_id.tobytes())
            self._hash.update(batch.data.tobytes())
        self.frames += len(batch)
        if self.first_frame_s is None:
            self.first_frame_s = float(batch.t_s[0])
        self.last_frame_s = float(batch.t_s[-1])
        for lst in self.listeners:
            lst.on_frames(batch)
        q = self.decoder.decode(batch)
        self._add(q.counts)
        self._watch_ignition(q.ignition)
        return self._process(q.samples, q.counts)

    def push_samples(self, samples: Mapping[str, tuple[np.ndarray, np.ndarray]]
                     ) -> list[SecondRecord]:
        """Process decoded quantities instead of frames: ``quantity -> (t_s, value)``,
        time stamps in s on the source's clock (in order per quantity), values in SI.

        The rest of the chain is the one frames go through (unit checks,
        resampling of each quantity on its own time stamps, classification),
        so a quantity at any rate is treated as a CAN signal at that rate.
        """
        got = {q: SignalSamples(np.asarray(t, np.float64), np.asarray(v, np.float64))
               for q, (t, v) in samples.items() if np.size(t)}
        if not got:
            return []
        lo = min(float(x.t_s[0]) for x in got.values())
        hi = max(float(x.t_s[-1]) for x in got.values())
        if self.first_frame_s is None:
            self.first_frame_s = lo
        self.last_frame_s = hi if self.last_frame_s is None else max(self.last_frame_s, hi)
        self.frames += sum(x.t_s.size for x in got.values())
        return self._process(got, {})

    def _process(self, samples: Mapping[str, Any], counts: dict[str, int]
                 ) -> list[SecondRecord]:
        """Samples of decoded quantities through the unit check, resampler and classifier."""
        present = {name: s for name, s in samples.items() if s.t_s.size}
        for name, s in present.items():
            self.samples_seen[name] += int(np.count_nonzero(np.isfinite(s.value)))
            if name == "speed_mps":
                self._watch_motion(s.t_s, s.value)
            self._buffer_units(name, s.t_s, s.value)
        self._gps(samples)
        self._check_units(final=False)
        records: list[SecondRecord] = []
        for name, s in present.items():
            # Released in bounded parts: a gap between two frames never
            # becomes one huge array.
            for part in self._resampler.iter_push_quantity(name, s.t_s, s.value,
                                                           _PART_SAMPLES):
                records += self._classify(self._fix_counts(part, counts, name))
        return records

    def finish(self, start_time: datetime | None = None,
               source_counts: dict[str, int] | None = None) -> ClassifiedLog:
        """Flush everything and build the classified log.

        ``start_time``: overrides the start time derived from the bus clock
        (which is used when it looks like Unix time, else 1970-01-01);
        ``source_counts``: read errors of the source to include.
        """
        if self._finished is not None:
            return self._finished
        self._check_units(final=True)
        self._add(source_counts or {})
        for part in self._resampler.iter_finish(_PART_SAMPLES):
            self._classify(part)
        chain = self._ensure_chain(None)
        self._flush_pending(chain)
        log = chain.finish()
        t0 = self._t0_s or 0.0
        for r in log.seconds[self._seconds_sent:]:
            for lst in self.listeners:
                lst.on_second(t0, r)
        self._seconds_sent = len(log.seconds)
        self._emit_curves(log.curves)
        start = start_time or log.start_time
        digest = self._digest if self._digest is not None else (
            self._hash.hexdigest() if self._hash is not None else "")
        log = dataclasses.replace(log, start_time=start,
                                  log_id=make_log_id(self.vehicle_id, start, digest))
        self._finished = log
        return log

    # -- internals --------------------------------------------------------------------
    def _add(self, counts: dict[str, int]) -> None:
        for k, v in counts.items():
            if v:
                self.counts[k] = self.counts.get(k, 0) + int(v)
                # Sample-level counts travel with the chunks; frame-level ones here.
                if k.startswith(("can/", "read/")):
                    self._pending[k] = self._pending.get(k, 0) + int(v)

    def _add_pending(self, counts: dict[str, int]) -> None:
        for k, v in counts.items():
            self._pending[k] = self._pending.get(k, 0) + int(v)

    def _rebase(self, batch: FrameBatch) -> FrameBatch:
        t = batch.t_s + self._offset_s
        n_jumps = 0
        while True:
            first = t[0] if self._latest_s is None else self._latest_s
            # Compare each frame with the latest time so far, so that senders
            # interleaved a few ms apart never look like a jump.
            latest = np.maximum.accumulate(np.concatenate(([first], t[:-1])))
            step = t - latest
            bad = np.flatnonzero((step > self.max_jump_s) | (step < -_BACK_JUMP_S))
            if not bad.size:
                break
            j = int(bad[0])
            shift = float(latest[j] - t[j]) + _REBASED_GAP_S
            t[j:] += shift
            self._offset_s += shift
            n_jumps += 1
        if n_jumps:
            self._add({"can/time_jump": n_jumps})
        self._latest_s = float(max(t.max(), self._latest_s or -math.inf))
        if not self._offset_s:
            return batch
        return dataclasses.replace(batch, t_s=t)

    def _fix_counts(self, chunk: UniformSignals, counts: dict[str, int],
                    name: str) -> UniformSignals:
        """Count a DBC-range NaN once (as dbc_range), not again as not_finite."""
        n = counts.get(f"{name}/dbc_range", 0)
        if not n:
            return chunk
        rej = dict(chunk.rejections)
        key = f"{name}/not_finite"
        left = rej.get(key, 0) - n
        if left > 0:
            rej[key] = left
        else:
            rej.pop(key, None)
        rej[f"{name}/dbc_range"] = rej.get(f"{name}/dbc_range", 0) + n
        return dataclasses.replace(chunk, rejections=rej)

    def _watch_ignition(self, ign: Any) -> None:
        if ign is None or not ign.t_s.size or self.smap.ignition is None:
            return
        off = ign.value == self.smap.ignition.off_value
        if (~off).any():
            self._ignition_on = True
            last_on = int(np.flatnonzero(~off)[-1])
            off = off.copy()
            off[:last_on] = False
        if self._ignition_on and off.any() and self.ended is None:
            self.ended = "ignition_off"

    def _watch_motion(self, t_s: np.ndarray, v: np.ndarray) -> None:
        moving = v >= STANDSTILL_MPS
        if moving.any():
            self._last_moving_s = float(t_s[np.flatnonzero(moving)[-1]])
            self.last_speed_mps = float(v[-1])
        elif v.size:
            self.last_speed_mps = float(v[-1])
        if (self.standstill_end_s is not None and self._last_moving_s is not None
                and self.ended is None
                and float(t_s[-1]) - self._last_moving_s >= self.standstill_end_s):
            self.ended = "standstill"

    def _buffer_units(self, name: str, t_s: np.ndarray, v: np.ndarray) -> None:
        if self._unit_buf is not None:
            self._unit_buf[name].append((t_s, v))

    def _check_units(self, final: bool) -> None:
        buf = self._unit_buf
        if buf is None or self.first_frame_s is None or self.last_frame_s is None:
            return
        if not final and self.last_frame_s - self.first_frame_s < self.unit_window_s:
            return
        self._unit_buf = None
        series = {q: (np.concatenate([a for a, _ in parts]), np.concatenate([b for _, b in parts]))
                  for q, parts in buf.items() if parts}
        base = next((q for q in ("susp_front_m", *CANONICAL) if q in series), None)
        if base is None:
            return
        t = series[base][0]
        columns = {}
        for q, (tq, vq) in series.items():
            order = np.argsort(tq, kind="stable")
            columns[q] = vq if q == base else np.interp(t, tq[order], vq[order])
        try:
            check_units(t, columns)
        except SignalError as exc:
            raise SignalError(f"{exc} (signal map {self.smap.source})") from None

    def _gps(self, samples: Mapping[str, Any]) -> None:
        lat, lon = samples.get("lat_deg"), samples.get("lon_deg")
        if lat is None or lon is None or not self.listeners:
            return
        ok = np.isfinite(lat.value)
        lat_t, lat_v = lat.t_s[ok], lat.value[ok]
        if self._last_lat is not None:
            lat_t = np.concatenate(([self._last_lat[0]], lat_t))
            lat_v = np.concatenate(([self._last_lat[1]], lat_v))
        if lat_t.size:
            self._last_lat = (float(lat_t[-1]), float(lat_v[-1]))
            # Pair each longitude with the latest latitude before it (pages alternate).
            j = np.searchsorted(lat_t, lon.t_s, side="left") - 1
            use = (j >= 0) & np.isfinite(lon.value)
            use[use] &= (lon.t_s[use] - lat_t[j[use]]) <= 1.0
            for i in np.flatnonzero(use).tolist():
                for lst in self.listeners:
                    lst.on_gps(float(lon.t_s[i]), float(lat_v[j[i]]), float(lon.value[i]))

    def _ensure_chain(self, t0_s: float | None) -> RideClassifier:
        if self._chain is None:
            if t0_s is not None:
                self._t0_s = t0_s
            start = (datetime.fromtimestamp(self._t0_s, tz=UTC)
                     if self._t0_s is not None and self._t0_s > 1e9
                     else datetime(1970, 1, 1, tzinfo=UTC))
            self._chain = RideClassifier(self.vehicle, self.fs_hz, vehicle_id=self.vehicle_id,
                                         start_time=start, source_digest=self._digest or "",
                                         settings=self.settings)
        return self._chain

    def _flush_pending(self, chain: RideClassifier) -> list[SecondRecord]:
        if not self._pending:
            return []
        pending, self._pending = self._pending, {}
        empty = np.zeros(0)
        return chain.push(UniformSignals(fs_hz=self.fs_hz, t0_s=self._t0_s or 0.0,
                                         speed_mps=empty, susp_front_m=empty,
                                         susp_rear_m=empty, lean_rad=empty,
                                         extra={q: empty for q in self.smap.quantities
                                                if q not in CANONICAL},
                                         rejections=pending))

    def _classify(self, chunk: UniformSignals) -> list[SecondRecord]:
        if not chunk.n_samples and self._chain is None:
            # No grid yet (so no ride start): hold the counts until there is one.
            self._add_pending(chunk.rejections)
            return []
        if not chunk.n_samples and not chunk.rejections and not self._pending:
            return []
        chain = self._ensure_chain(chunk.t0_s if chunk.n_samples else None)
        if chunk.n_samples:
            for lst in self.listeners:
                lst.on_signals(chunk)
        records = chain.push(chunk)
        records += self._flush_pending(chain)
        if records:
            self.last_record = records[-1]
            t0 = self._t0_s or 0.0
            for r in records:
                for lst in self.listeners:
                    lst.on_second(t0, r)
            self._seconds_sent += len(records)
        return records

    def _emit_curves(self, curves: Iterable[Curve]) -> None:
        t0 = self._t0_s or 0.0
        for c in list(curves)[self._curves_sent:]:
            for lst in self.listeners:
                lst.on_curve(t0, c)
            self._curves_sent += 1

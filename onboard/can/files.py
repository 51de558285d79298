"""CAN log files to classified logs, one per ride: readers -> ride splitter -> sessions.

:func:`classify_can_files` reads CAN log files in order (a directory of
rotated recordings is several files), cuts their frames into rides by the
rules of :mod:`onboard.rides` (no frame for more than ``ride_gap_s``
forwards, or the clock set back by more: a new ride; a single frame whose
time stamp jumps that far while its neighbours agree: a glitch, dropped and
counted as ``can/time_jump``), and classifies each ride with its own
:class:`onboard.can.session.RideSession`. Frames whose time stamp is not a
finite time within +-4.1e9 s (2100 as Unix time) are dropped and counted
(``can/time_not_finite``, ``can/time_out_of_range``).

A ride is skipped, with a note, when a needed quantity never arrives in it
or it has fewer frames than seconds (a CAN bus carries hundreds of frames per
second; sparser "rides" are stray frames). Memory follows the frames, not
the time they span: a ride that turns out sparse is dropped as soon as its
seconds outnumber its frames by :data:`SPARSE_SLACK_S`. With no usable ride
the whole input is an error naming what is missing.

Read errors of a file (``read/...``) are counted in the log of the ride that
was being read when the file ended.

Imports numpy and :mod:`onboard` modules below it.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from onboard.can.dbc import SignalMap
from onboard.can.formats import open_reader
from onboard.can.frames import FrameBatch, concat_batches
from onboard.can.session import RideSession
from onboard.classified_log import ClassifiedLog
from onboard.errors import InputError, SignalError
from onboard.resample import MAX_TIME_S
from onboard.rides import RIDE_GAP_S, RideSplit, RideSplitter
from onboard.signals import CANONICAL

if TYPE_CHECKING:
    from onboard.can.mf4 import ChannelMap

__all__ = ["SPARSE_SLACK_S", "CanRide", "CanRides", "classify_can_files", "classify_decoded_mf4"]

#: Seconds a ride may run ahead of its frame count before it is dropped as sparse.
SPARSE_SLACK_S = 600.0


@dataclass(frozen=True)
class CanRide:
    """One classified ride: its number in the input (0-based, skipped rides
    count), its log, the bus time of its second 0 and its frames."""

    index: int
    log: ClassifiedLog
    ride_start_s: float
    frames: int


@dataclass
class CanRides:
    """What :func:`classify_can_files` made: the rides, all frames read, notes."""

    rides: list[CanRide] = field(default_factory=list)
    frames: int = 0
    notes: list[str] = field(default_factory=list)
    skipped: int = 0


class _Ride:
    def __init__(self, index: int, session: RideSession) -> None:
        self.index = index
        self.session = session
        self.frames = 0
        self.first_s = np.nan
        self.last_s = np.nan
        self.sparse = False
        self.counts: dict[str, int] = {}
        self.result: CanRide | str | None = None  # the ride, or why it is skipped

    def count(self, key: str, n: int) -> None:
        if n:
            self.counts[key] = self.counts.get(key, 0) + int(n)

    def push(self, batch: FrameBatch) -> None:
        if not len(batch):
            return
        self.frames += len(batch)
        t = batch.t_s
        self.first_s = float(np.fmin(self.first_s, t.min()))
        self.last_s = float(np.fmax(self.last_s, t.max()))
        if self.last_s - self.first_s > self.frames + SPARSE_SLACK_S:
            self.sparse = True
        if not self.sparse:
            self.session.push(batch)

    def close(self, smap: SignalMap, db: Any) -> None:
        """Finish the ride: its classified log, or the reason it is skipped."""
        why = _unusable(self, smap, db)
        if why is not None:
            self.result = why
            return
        log = self.session.finish(source_counts=self.counts)
        t0 = self.session.ride_start_s
        self.result = CanRide(self.index, log, t0 if t0 is not None else 0.0, self.frames)


def classify_can_files(files: Sequence[Path], make_session: Callable[[], RideSession],
                       smap: SignalMap, db: Any, ride_gap_s: float = RIDE_GAP_S,
                       source: str | Path = "", batch_size: int = 65536,
                       channel: str | None = None) -> CanRides:
    """Classify the frames of ``files`` ride by ride (rules in the module docstring).

    ``make_session``: a new :class:`RideSession` for each ride, called in ride
    order (ride k is the k-th call; its
    ``max_jump_s`` should be at least ``ride_gap_s``, so that it never
    re-bases what is a real gap inside a ride); ``smap``/``db``: to name a
    missing quantity; ``source``: the input as the user named it, for
    messages; ``batch_size``: frames read at a time (any gives the same rides);
    ``channel``: read only this bus of a multi-bus log (a log with several
    buses read whole gets a note naming them).
    """
    out = CanRides()
    splitter = RideSplitter(ride_gap_s)
    rides: list[_Ride] = [_Ride(0, make_session())]
    held: FrameBatch | None = None

    def route(batch: FrameBatch, split: RideSplit) -> None:
        if split.glitch.any():
            rides[-1].count("can/time_jump", int(np.count_nonzero(split.glitch)))
        for k in np.unique(split.ride).tolist():
            while len(rides) <= k:
                rides[-1].close(smap, db)  # a ride ends where the next begins
                rides.append(_Ride(len(rides), make_session()))
            rides[k].push(batch.select((split.ride == k) & ~split.glitch))

    buses: Counter[str] = Counter()
    for f in files:
        reader = open_reader(f, batch_size=batch_size, channel=channel)
        for batch in reader.batches():
            batch = _valid_times(batch, rides[-1])
            # The splitter keeps the time of a frame it cannot decide yet (a
            # jump at the end of a batch) and decides it with the next push;
            # the frame itself waits here.
            split = splitter.push(batch.t_s)
            if held is not None:
                batch = concat_batches([held, batch])
                held = None
            if len(split) < len(batch):
                held = batch.select(np.arange(len(split), len(batch)))
                batch = batch.select(np.arange(len(split)))
            route(batch, split)
        out.frames += reader.frames
        buses.update(reader.channels)
        out.notes.extend(reader.errors)
        for k, v in reader.counts.items():
            rides[-1].count(k, v)
    last = splitter.finish()
    if held is not None:
        route(held, last)
    if channel is not None and buses and not buses.get(channel):
        raise InputError(f"{source}: no frames on bus {channel!r} (--channel); the log has "
                         f"{_bus_list(buses)}")
    if not out.frames:
        raise InputError(f"{source}: no CAN frames could be read"
                         + (f" ({'; '.join(out.notes)})" if out.notes else ""))
    if channel is None and len(buses) > 1:
        out.notes.append(f"the log holds {len(buses)} buses ({_bus_list(buses)}), read "
                         "together; select one with --channel if their ids differ in meaning")
    rides[-1].close(smap, db)
    problems: list[str] = []
    for i, ride in enumerate(rides):
        if isinstance(ride.result, CanRide):
            out.rides.append(ride.result)
        else:
            why = str(ride.result)
            problems.append(why if len(rides) == 1 else f"ride {i + 1} ({ride.frames} frames): "
                            + why)
    out.skipped = len(problems)
    if not out.rides:
        detail = f" ({'; '.join(out.notes)})" if out.notes else ""
        if len(rides) == 1:
            raise SignalError(f"{source}: {problems[0]}{detail}")
        raise SignalError(f"{source}: none of its {len(rides)} rides (frames more than "
                          f"{ride_gap_s:g} s apart) can be used; {problems[0]}{detail}")
    if len(rides) > 1:
        out.notes.append(f"{len(rides)} rides (frames more than {ride_gap_s:g} s apart start a "
                         f"new one): {len(out.rides)} used"
                         + (f", {len(problems)} skipped" if problems else ""))
    out.notes.extend(f"skipped {p}" for p in problems[:5])
    return out


def _bus_list(buses: Counter[str]) -> str:
    return ", ".join(f"bus {k or '(unnamed)'} ({n} frames)" for k, n in sorted(buses.items()))


def classify_decoded_mf4(path: Path, cmap: ChannelMap, make_session: Callable[[], RideSession],
                         ride_gap_s: float = RIDE_GAP_S, window_s: float = 60.0) -> CanRides:
    """Classify a decoded-signal MF4 ride by ride (:mod:`onboard.can.mf4`).

    Rides are cut on the speed channel's time stamps by the rules of
    :mod:`onboard.rides` (a glitched stamp is dropped and counted as
    ``read/speed_mps/time_jump``); every channel's samples go to the ride
    whose span of speed stamps (a second either side) they fall in, and are
    pushed ``window_s`` of time at a time (only windows that hold samples),
    so each quantity is resampled at its own rate. A stamp that is not
    finite, goes back in its channel or falls in no ride is dropped and
    counted as ``read/<quantity>/bad_time`` in the first ride's log.
    """
    from onboard.can.mf4 import read_mf4_signals
    from onboard.rides import ride_bounds, split_rides

    got = read_mf4_signals(path, cmap)
    out = CanRides(notes=list(got.notes))
    t_speed, _ = got.samples["speed_mps"]
    split = split_rides(t_speed, ride_gap_s)
    keep = ~split.glitch & np.isfinite(t_speed)
    bounds = ride_bounds(split)
    # Each ride spans its speed stamps; the other channels' samples are taken
    # within that span (and a second either side), so one wild stamp in another
    # channel neither makes a ride of its own nor a span of years to step through.
    spans = [(float(np.min(t_speed[a:b][keep[a:b]])), float(np.max(t_speed[a:b][keep[a:b]])))
             for a, b in bounds if keep[a:b].any()]
    samples = {q: _ordered(t, v) for q, (t, v) in got.samples.items() if q != "speed_mps"}
    samples["speed_mps"] = _ordered(t_speed[keep], got.samples["speed_mps"][1][keep])
    # Stamps that are not finite, go back, or fall in no ride's span: counted.
    dropped = {q: int(got.samples[q][0].size) for q in samples}
    dropped["speed_mps"] -= int(np.count_nonzero(split.glitch))
    parts = []
    for lo, hi in spans:
        part = {}
        for q, (t, v) in samples.items():
            inside = (t >= lo - 1.0) & (t <= hi + 1.0)
            part[q] = (t[inside], v[inside])
            dropped[q] -= int(np.count_nonzero(inside))
        parts.append(part)
    problems: list[str] = []
    for k, ((lo, _hi), part) in enumerate(zip(spans, parts, strict=True)):
        session = make_session()
        n = sum(t.size for t, _ in part.values())
        out.frames += n
        # Pushed window by window of time, only the windows that hold samples.
        stamps = np.concatenate([t for t, _ in part.values()])
        for w in np.unique(np.floor((stamps - lo) / window_s)):
            a, b = lo + w * window_s, lo + (w + 1) * window_s
            session.push_samples({q: (t[(t >= a) & (t < b)], v[(t >= a) & (t < b)])
                                  for q, (t, v) in part.items()})
        missing = [q for q in session.missing_quantities() if q in CANONICAL]
        if missing:
            problems.append(f"no valid samples of {', '.join(missing)} (channels "
                            f"{', '.join(repr(cmap.ref(q).channel) for q in missing)})")
            continue
        counts: dict[str, int] = {}
        if k == 0:
            if split.glitch.any():
                counts["read/speed_mps/time_jump"] = int(np.count_nonzero(split.glitch))
            counts.update({f"read/{q}/bad_time": c for q, c in dropped.items() if c})
        log = session.finish(source_counts=counts)
        t_start = session.ride_start_s
        out.rides.append(CanRide(k, log, t_start if t_start is not None else 0.0, n))
    out.skipped = len(problems)
    if not out.rides:
        raise SignalError(f"{path}: {problems[0] if problems else 'no samples'}")
    if len(spans) > 1:
        out.notes.append(f"{len(spans)} rides (samples more than {ride_gap_s:g} s apart start "
                         f"a new one): {len(out.rides)} used")
    out.notes.extend(f"skipped a ride: {p}" for p in problems[:5])
    return out


def _ordered(t_s: np.ndarray, value: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A channel's samples with finite time stamps, each later than all before it
    (a stamp that goes back is dropped, as a CAN log's are)."""
    t = np.asarray(t_s, dtype=np.float64)
    v = np.asarray(value, dtype=np.float64)
    ok = np.isfinite(t)
    t, v = t[ok], v[ok]
    if t.size > 1:
        prior = np.maximum.accumulate(np.concatenate(([-np.inf], t[:-1])))
        later = t > prior
        t, v = t[later], v[later]
    return t, v


def _valid_times(batch: FrameBatch, ride: _Ride) -> FrameBatch:
    """Drop frames whose time stamp is no time (counted in the current ride)."""
    t = batch.t_s
    finite = np.isfinite(t)
    ok = finite & (np.abs(t) <= MAX_TIME_S)
    if ok.all():
        return batch
    ride.count("can/time_not_finite", int(np.count_nonzero(~finite)))
    ride.count("can/time_out_of_range", int(np.count_nonzero(finite & ~ok)))
    return batch.select(ok)


def _unusable(ride: _Ride, smap: SignalMap, db: Any) -> str | None:
    if ride.sparse or (ride.frames and ride.last_s - ride.first_s > ride.frames):
        return (f"{ride.frames} frames over {ride.last_s - ride.first_s:.6g} s, fewer than "
                "one per second: stray frames, not a ride")
    missing = [q for q in ride.session.missing_quantities() if q in CANONICAL]
    if not missing:
        return None
    ids = {m.name: m.frame_id for m in db.messages}
    names = ", ".join(f"{r.quantity} (message {r.message} id 0x{ids[r.message]:X}, "
                      f"signal {r.signal})" for r in (smap.ref(q) for q in missing))
    return (f"{ride.frames} frames read but none carries a valid {names}; check that --dbc "
            "and --signals describe this bus")

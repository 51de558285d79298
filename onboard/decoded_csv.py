"""A decoded-signal CSV read as the rides it holds, each resampled in bounded parts.

:func:`read_decoded_rides` reads a decoded-signal CSV (docs/architecture.md §4.2: header
``t_s,speed_mps,susp_front_m,susp_rear_m,lean_rad`` plus optional columns)
and returns a :class:`DecodedCsv`: the time unit it found, the rides, the
rides it could not use and why. Each :class:`DecodedRide` resamples its rows
on demand (:meth:`DecodedRide.chunks`) in parts of a bounded number of grid
points, so memory follows the rows of the file, never the time they span.

The time column, in order (the rules of :mod:`onboard.rides`):

1. Unit: a median ``t_s`` that is a Unix time of 2000..2100 in ms, us or ns
   is converted to s (and said so in :attr:`DecodedCsv.notes`).
2. Range: a finite ``t_s`` beyond 4.1e9 s (2100 as Unix time) is not a time;
   the file is refused with an error naming the row.
3. Rides: no rows for more than ``ride_gap_s`` (forwards, or the clock set
   back by more) starts a new ride; a single row whose time jumps that far
   while its neighbours agree is a clock glitch: it is dropped and counted as
   ``<quantity>/time_jump`` in the ride's rejections.
4. A ride is used if every canonical quantity has at least 2 valid samples
   (the rules of :func:`onboard.resample.sample_checks`) and it has at least
   one row per second of its span (decoded signals come at tens of Hz; a
   sparser "ride" is a misread time unit or stray rows). Other rides are
   skipped with the reason; a file with no usable ride is an error.

Rows are named by their number among the data rows (1 = the first row after
the header) and their ``t_s``, which finds them in any editor.

Imports numpy and :mod:`onboard` modules below it (csvio, errors, resample,
rides, unit_checks); :mod:`onboard.signals`, the public face of signal input,
builds on this module (``read_decoded_csv``: one ride).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from onboard.csvio import read_csv_columns
from onboard.errors import SignalError
from onboard.resample import (
    CANONICAL,
    DEFAULT_MAX_GAP_S,
    GPS,
    GPS_MAX_GAP_S,
    MAX_TIME_S,
    OPTIONAL,
    Resampler,
    UniformSignals,
    concat,
    sample_checks,
)
from onboard.rides import RIDE_GAP_S, epoch_unit, ride_bounds, split_rides
from onboard.unit_checks import check_units

__all__ = ["CANONICAL_WITH_T_S", "CHUNK_SAMPLES", "DecodedCsv", "DecodedRide", "SkippedRide",
           "read_decoded_rides"]

#: The required header of a decoded-signal CSV, in order.
CANONICAL_WITH_T_S: tuple[str, ...] = ("t_s", *CANONICAL)

#: Grid points per part of :meth:`DecodedRide.chunks` (bounds memory, not results).
CHUNK_SAMPLES = 1 << 16
_ROWS_PER_PUSH = 1 << 16
_UNIT_NAMES = {"ms": "milliseconds", "us": "microseconds", "ns": "nanoseconds"}


@dataclass(frozen=True)
class SkippedRide:
    """A stretch of rows that is not a usable ride: data rows ``first_row..last_row``."""

    first_row: int
    last_row: int
    t_first_s: float
    reason: str

    def describe(self) -> str:
        """One line naming the rows and the reason."""
        rows = (f"row {self.first_row}" if self.first_row == self.last_row
                else f"rows {self.first_row}..{self.last_row}")
        return f"{rows} (t_s from {self.t_first_s:.9g} s): {self.reason}"


@dataclass(frozen=True, eq=False)
class DecodedRide:
    """One ride of a decoded-signal CSV: its rows (times in s), resampled on demand.

    ``first_row``/``last_row``: data row numbers (1-based) in the file;
    ``t_start_s``/``t_end_s``: its first and last valid time, s;
    ``glitches``: rows dropped as clock glitches.
    """

    index: int
    first_row: int
    last_row: int
    t_start_s: float
    t_end_s: float
    fs_hz: float
    max_gap_s: float
    gps_max_gap_s: float
    columns: Mapping[str, np.ndarray] = field(repr=False)
    glitches: int = 0

    @property
    def duration_s(self) -> float:
        """Time from the first to the last valid row, s."""
        return self.t_end_s - self.t_start_s

    def chunks(self, max_samples: int = CHUNK_SAMPLES) -> Iterator[UniformSignals]:
        """The ride on the grid ``t0 + k / fs_hz``, in parts of at most ``max_samples``.

        The parts concatenate (:func:`onboard.signals.concat`) to the whole
        ride; empty parts that carry nothing are left out.
        """
        t = self.columns["t_s"]
        optional = [q for q in OPTIONAL if q in self.columns]
        names = (*CANONICAL, *optional)
        resampler = Resampler(
            fs_hz=self.fs_hz,
            max_gap_s={q: self.gps_max_gap_s if q in GPS else self.max_gap_s for q in names},
            quantities=names,
        )
        first = True
        for part in self._parts(resampler, t, optional, max_samples):
            if first and self.glitches:
                rej = dict(part.rejections)
                for q in names:
                    rej[f"{q}/time_jump"] = self.glitches
                part = _with_rejections(part, rej)
            first = False
            if part.n_samples or part.rejections or part.gaps:
                yield part

    def signals(self) -> UniformSignals:
        """The whole ride at once (memory grows with its span: prefer :meth:`chunks`)."""
        return concat(list(self.chunks()))

    def _parts(self, resampler: Resampler, t: np.ndarray, optional: list[str],
               max_samples: int) -> Iterator[UniformSignals]:
        for q in optional:
            keep = ~np.isnan(self.columns[q]) if q in GPS else np.ones(t.shape, dtype=bool)
            yield from resampler.iter_push_quantity(q, t[keep], self.columns[q][keep],
                                                    max_samples)
        for a in range(0, t.size, _ROWS_PER_PUSH):
            b = a + _ROWS_PER_PUSH
            yield from resampler.iter_push(t[a:b], {q: self.columns[q][a:b] for q in CANONICAL},
                                           max_samples)
        yield from resampler.iter_finish(max_samples)


def _with_rejections(part: UniformSignals, rejections: dict[str, int]) -> UniformSignals:
    return dataclasses.replace(part, rejections=rejections)


@dataclass(frozen=True)
class DecodedCsv:
    """What :func:`read_decoded_rides` found in a file.

    ``time_unit``: ``"s"``, or ``"ms"``/``"us"``/``"ns"`` when ``t_s`` was Unix
    time in that unit (converted to s); ``notes``: one line per thing the
    reader decided for the user (unit, glitches, skipped rides).
    """

    path: Path
    rides: tuple[DecodedRide, ...]
    skipped: tuple[SkippedRide, ...]
    time_unit: str
    glitch_rows: tuple[int, ...]
    notes: tuple[str, ...]


def read_decoded_rides(
    path: str | Path,
    fs_hz: float = 200.0,
    max_gap_s: float = DEFAULT_MAX_GAP_S,
    gps_max_gap_s: float = GPS_MAX_GAP_S,
    ride_gap_s: float = RIDE_GAP_S,
) -> DecodedCsv:
    """Read a decoded-signal CSV as rides (rules in the module docstring).

    ``fs_hz``: resampling rate, Hz; ``max_gap_s``: longest interpolated
    interval, s (``gps_max_gap_s`` for ``lat_deg``/``lon_deg``, whose empty
    cells mean "no fix"); ``ride_gap_s``: longer without data ends a ride, s.

    Raises
    ------
    InputError
        Missing, unreadable or non-regular file, no data rows, a cell that is
        not a number (:func:`onboard.csvio.read_csv_columns`).
    SignalError
        Missing columns, a unit that looks wrong
        (:func:`onboard.signals.check_units`), a time beyond 2100, or no
        usable ride.
    """
    Resampler(fs_hz=fs_hz, max_gap_s=max_gap_s)  # refuse bad settings before reading
    p = Path(path)
    columns = read_csv_columns(p)
    missing = [c for c in CANONICAL_WITH_T_S if c not in columns]
    if missing:
        raise SignalError(
            f"{p}: missing column(s) {missing}; a decoded-signal CSV needs the header"
            f" {','.join(CANONICAL_WITH_T_S)} (optionally also {','.join(OPTIONAL)})"
        )
    notes: list[str] = []
    raw_t = columns["t_s"]
    t = raw_t
    unit = epoch_unit(raw_t)
    if unit is not None:
        t = raw_t * unit[1]
        notes.append(f"t_s is Unix time in {_UNIT_NAMES[unit[0]]} (its median "
                     f"{np.median(raw_t[np.isfinite(raw_t)]):.6g} is a date of 2000..2100 in "
                     f"{unit[0]}); converted to s")
    far = np.flatnonzero(np.isfinite(t) & (np.abs(t) > MAX_TIME_S))
    if far.size:
        i = int(far[0])
        more = f" (and {far.size - 1} more rows)" if far.size > 1 else ""
        raise SignalError(
            f"{p}: row {i + 1}: t_s = {raw_t[i]:.6g} is not a time{more}: t_s is seconds from "
            "the start of the ride, or Unix time in s, ms, us or ns (before 2100); "
            "fix or delete the row" + _unit_hint(t))
    check_units(t, columns)
    split = split_rides(t, ride_gap_s)
    glitch_rows = tuple(int(i) + 1 for i in np.flatnonzero(split.glitch))
    if glitch_rows:
        shown = ", ".join(f"row {r} (t_s = {raw_t[r - 1]:.9g})" for r in glitch_rows[:3])
        notes.append(f"{len(glitch_rows)} time stamp(s) more than {ride_gap_s:g} s away from "
                     f"their neighbours dropped as clock glitches: {shown}"
                     + (", ..." if len(glitch_rows) > 3 else ""))
    keep_cols = {"t_s": t, **{q: columns[q] for q in (*CANONICAL, *OPTIONAL) if q in columns}}
    bounds = ride_bounds(split)
    rides: list[DecodedRide] = []
    skipped: list[SkippedRide] = []
    for a, b in bounds:
        keep = ~split.glitch[a:b]
        cols = {q: v[a:b][keep] for q, v in keep_cols.items()}
        why, t_lo, t_hi = _unusable(cols)
        if why is not None:
            skipped.append(SkippedRide(a + 1, b, float(t[a]), why))
            continue
        rides.append(DecodedRide(
            index=len(rides), first_row=a + 1, last_row=b, t_start_s=t_lo, t_end_s=t_hi,
            fs_hz=fs_hz, max_gap_s=max_gap_s, gps_max_gap_s=gps_max_gap_s, columns=cols,
            glitches=int(np.count_nonzero(~keep))))
    several = len(bounds) > 1
    if not rides:
        if not several:
            raise SignalError(f"{p}: {skipped[0].reason}" + _unit_hint(t))
        raise SignalError(
            f"{p}: none of its {len(bounds)} rides (rows more than {ride_gap_s:g} s apart "
            f"start a new one) can be used; the first: {skipped[0].describe()}"
            + _unit_hint(t))
    if several:
        notes.append(f"{len(bounds)} rides (rows more than {ride_gap_s:g} s apart start a new "
                     f"one): {len(rides)} used" + (f", {len(skipped)} skipped" if skipped else ""))
    notes.extend(f"skipped {s.describe()}" for s in skipped[:5])
    if len(skipped) > 5:
        notes.append(f"skipped {len(skipped) - 5} more stretches of rows")
    return DecodedCsv(p, tuple(rides), tuple(skipped), unit[0] if unit else "s", glitch_rows,
                      tuple(notes))


def _unusable(cols: Mapping[str, np.ndarray]) -> tuple[str | None, float, float]:
    """Why a ride's rows cannot be resampled (or None), and its first and last valid time."""
    t = cols["t_s"]
    n = t.size
    placed_any = np.zeros(n, dtype=bool)
    for q in CANONICAL:
        placed, bad, reasons = sample_checks(q, t, cols[q])
        n_valid = int(np.count_nonzero(placed & ~bad))
        if n_valid < 2:
            rejected = {f"{q}/{r}": k for r, k in reasons.items()}
            return (f"{q} has {n_valid} valid sample(s) of {n}, at least 2 are needed to "
                    f"resample (rejected: {rejected or 'none'})"), 0.0, 0.0
        placed_any |= placed
    times = t[placed_any]
    t_lo, t_hi = float(times.min()), float(times.max())
    if t_hi - t_lo > n:
        return (f"{n} rows over {t_hi - t_lo:.6g} s, fewer than one per second: decoded "
                "signals come at tens of Hz"), t_lo, t_hi
    return None, t_lo, t_hi


def _unit_hint(t: np.ndarray) -> str:
    """A hint when rows are far apart: the time unit is the usual cause."""
    steps = np.diff(t[np.isfinite(t)])
    if not steps.size:
        return ""
    median = float(np.median(np.abs(steps)))
    if median <= 1.0:
        return ""
    return (f"; its rows are {median:.6g} s apart (median): t_s must be in seconds; "
            "if it counts ms, us or ns from the start, divide it by 1e3, 1e6 or 1e9")

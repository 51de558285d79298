"""Decoded signals in, uniform validated samples out.

The public face of signal input: the canonical quantities, the
:class:`UniformSignals` data model, the streaming :class:`Resampler` and
:func:`concat` (all defined in :mod:`onboard.resample` and re-exported here),
whole-file unit checks, and the decoded-signal CSV reader and writer
(docs/architecture.md §4.2 "Decoded-signal CSV").

Unit checks (:func:`check_units`) look at the raw values of a whole file,
before any sample is rejected, because a signal in the wrong unit is mostly
rejected as out of range and would otherwise show up only as NaN:

- Suspension in millimetres: the 5-95 % spread of the travel while moving
  (speed >= 2.5 in the file's own unit, over at least 10 samples, else over
  all samples) exceeds 0.5, or the median of |s| exceeds 5. In metres the
  whole travel of a motorcycle is below 0.3 m, so neither can happen; in mm
  riding moves the wheel by more than 0.5 mm, and a sensor referenced at full
  extension reads tens of mm (static sag) even at rest. Not detectable: a
  file that never moves and is referenced at static equilibrium, which has
  nothing to classify anyway.
- Lean in degrees: at least 1 % of the finite samples, and at least 10, have
  |lean| > 1.6. No motorcycle leans past 1.2 rad, and lying on its side it
  reads at most pi/2 < 1.6; in degrees the wobble of straight riding, every
  curve and the side stand all exceed 1.6.
- Speed in km/h: decided only with GPS. Integrated speed over the moving
  intervals between consecutive fixes (at most 5 s apart, at least 200 m of
  GPS track in total) is compared with the GPS distance; a ratio of
  2.9..4.5 (3.6 +- 25 %) is km/h. Magnitude alone cannot tell: 20-60 km/h
  of town riding read as 20-60 m/s is a plausible motorway ride, so without
  GPS only values above 100 m/s are rejected (and counted).

Reading a CSV never fails on a bad sample: it is rejected and counted (see
:mod:`onboard.resample` for the rules). It fails (``InputError`` from
:mod:`onboard.csvio`, ``SignalError`` here) on a missing file, an empty file,
no data rows, a cell that is not a number, missing columns, a unit that looks
wrong, and fewer than 2 valid samples of a canonical quantity. A ride that
never moves is valid: it is returned, and the caller reports "no motion"
(:attr:`UniformSignals.has_motion`).

Imports numpy, :mod:`onboard.csvio`, :mod:`onboard.errors` and
:mod:`onboard.resample` (and, when reading a CSV, :mod:`onboard.decoded_csv`,
which builds on this module).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from onboard.csvio import write_csv_columns
from onboard.errors import SignalError
from onboard.resample import (
    CANONICAL,
    DEFAULT_MAX_GAP_S,
    LIMITS,
    OPTIONAL,
    REJECTION_REASONS,
    STANDSTILL_MPS,
    Resampler,
    UniformSignals,
    concat,
)
from onboard.rides import RIDE_GAP_S

__all__ = [
    "CANONICAL",
    "CANONICAL_WITH_T_S",
    "DEFAULT_MAX_GAP_S",
    "GPS",
    "GPS_MAX_GAP_S",
    "LIMITS",
    "OPTIONAL",
    "REJECTION_REASONS",
    "STANDSTILL_MPS",
    "Resampler",
    "UniformSignals",
    "check_units",
    "concat",
    "read_decoded_csv",
    "write_decoded_csv",
]

#: The required header of a decoded-signal CSV, in order.
CANONICAL_WITH_T_S: tuple[str, ...] = ("t_s", *CANONICAL)
#: GPS columns: often logged slower than the rest, so an empty cell there
#: means "no fix in this row" rather than a rejected sample.
GPS: tuple[str, ...] = ("lat_deg", "lon_deg")
#: Default longest interpolated interval between GPS fixes, s (1 Hz GPS with
#: one missed fix).
GPS_MAX_GAP_S = 2.0

_EARTH_RADIUS_M = 6_371_008.8  # IUGG mean radius
_MM_SPREAD_M = 0.5
_MM_MEDIAN_M = 5.0
_DEG_LEAN_RAD = 1.6
_KMH_RATIO = (2.9, 4.5)
_KMH_MIN_GPS_M = 200.0
_KMH_MAX_FIX_DT_S = 5.0


def check_units(t_s: np.ndarray, columns: Mapping[str, np.ndarray]) -> None:
    """Raise :class:`SignalError` if a raw column looks like it has the wrong unit.

    ``t_s`` (s) and the columns (name -> raw values, same length) are a whole
    file or a long window of a live stream; absent columns are skipped. The
    rules are in the module docstring.
    """
    t = np.asarray(t_s, dtype=np.float64)
    speed = np.asarray(columns.get("speed_mps", np.full(t.shape, np.nan)), dtype=np.float64)
    moving = speed >= STANDSTILL_MPS
    for name in ("susp_front_m", "susp_rear_m"):
        if name not in columns:
            continue
        s = np.asarray(columns[name], dtype=np.float64)
        finite = np.isfinite(s)
        if not finite.any():
            continue
        ride = finite & moving
        spread_from = s[ride] if np.count_nonzero(ride) >= 10 else s[finite]
        p5, p95 = np.percentile(spread_from, [5.0, 95.0])
        median = float(np.median(np.abs(s[finite])))
        if p95 - p5 > _MM_SPREAD_M or median > _MM_MEDIAN_M:
            raise SignalError(
                f"{name} looks like millimetres: its 5-95 % spread is {p95 - p5:.3g}"
                f" and its median |value| {median:.3g}, while suspension travel in metres"
                " stays within 0.3 m; divide by 1000 or fix the signal map scale"
            )
    if "lean_rad" in columns:
        lean = np.asarray(columns["lean_rad"], dtype=np.float64)
        finite = np.isfinite(lean)
        n_big = int(np.count_nonzero(np.abs(lean[finite]) > _DEG_LEAN_RAD))
        if n_big >= max(10, 0.01 * np.count_nonzero(finite)):
            raise SignalError(
                f"lean_rad looks like degrees: {n_big} of {np.count_nonzero(finite)} samples"
                f" exceed {_DEG_LEAN_RAD} rad, more than a motorcycle can lean;"
                " multiply by pi/180 or fix the signal map scale"
            )
    if "speed_mps" in columns and all(g in columns for g in GPS):
        ratio = _speed_to_gps_ratio(t, speed, columns["lat_deg"], columns["lon_deg"])
        if ratio is not None and _KMH_RATIO[0] <= ratio[0] <= _KMH_RATIO[1]:
            raise SignalError(
                f"speed_mps looks like km/h: integrated it gives {ratio[1]:.0f} m where GPS"
                f" gives {ratio[2]:.0f} m (x{ratio[0]:.2f}); divide by 3.6 or fix the"
                " signal map scale"
            )


def _placed(t_s: np.ndarray) -> np.ndarray:
    """Mask of the time stamps the resampler places (finite, after all earlier ones)."""
    tt = np.where(np.isfinite(t_s), t_s, -np.inf)
    before = np.maximum.accumulate(np.concatenate(([-np.inf], tt)))[:-1]
    return np.isfinite(t_s) & (t_s > before)


def _speed_to_gps_ratio(
    t_s: np.ndarray, speed: np.ndarray, lat_deg: np.ndarray, lon_deg: np.ndarray
) -> tuple[float, float, float] | None:
    """(speed distance / GPS distance, both distances in m) over moving fix intervals."""
    placed = _placed(t_s)
    ok = placed & np.isfinite(speed)
    ts, vs = t_s[ok], speed[ok]
    if ts.size < 2:
        return None
    dist_m = np.concatenate(([0.0], np.cumsum(0.5 * (vs[1:] + vs[:-1]) * np.diff(ts))))
    lat = np.asarray(lat_deg, dtype=np.float64)
    lon = np.asarray(lon_deg, dtype=np.float64)
    fix = placed & np.isfinite(lat) & np.isfinite(lon)
    tf = t_s[fix]
    if tf.size < 2:
        return None
    phi, lam = np.radians(lat[fix]), np.radians(lon[fix])
    h = (
        np.sin(np.diff(phi) / 2) ** 2
        + np.cos(phi[1:]) * np.cos(phi[:-1]) * np.sin(np.diff(lam) / 2) ** 2
    )
    gps_m = 2 * _EARTH_RADIUS_M * np.arcsin(np.sqrt(np.minimum(h, 1.0)))
    wheel_m = np.diff(np.interp(tf, ts, dist_m))
    dt = np.diff(tf)
    # Only moving intervals: GPS jitter at standstill would add distance.
    use = (dt <= _KMH_MAX_FIX_DT_S) & (wheel_m >= STANDSTILL_MPS * dt)
    gps_total, wheel_total = float(gps_m[use].sum()), float(wheel_m[use].sum())
    if gps_total < _KMH_MIN_GPS_M:
        return None
    return wheel_total / gps_total, wheel_total, gps_total


def read_decoded_csv(
    path: str | Path,
    fs_hz: float = 200.0,
    max_gap_s: float = DEFAULT_MAX_GAP_S,
    gps_max_gap_s: float = GPS_MAX_GAP_S,
) -> UniformSignals:
    """Read a decoded-signal CSV of one ride and resample it onto ``t0 + k / fs_hz``.

    Parameters
    ----------
    path:
        CSV with header ``t_s,speed_mps,susp_front_m,susp_rear_m,lean_rad``
        (any order) and optionally the columns of :data:`OPTIONAL`; other
        columns are ignored. Times in s (or Unix time in ms, us, ns, which is
        converted), SI units as the names say.
    fs_hz:
        Output sample rate, Hz.
    max_gap_s:
        Longest interpolated interval between samples, s.
    gps_max_gap_s:
        The same for ``lat_deg``/``lon_deg``, whose empty cells mean "no fix".

    A file that holds several rides (no data for longer than
    :data:`onboard.rides.RIDE_GAP_S` between them) is an error here: read it
    with :func:`onboard.decoded_csv.read_decoded_rides`, which also resamples
    in bounded parts. The time rules are in that module's docstring.

    Raises
    ------
    InputError
        Missing or unreadable file, empty file, no data rows, a cell that is
        not a number (from :func:`onboard.csvio.read_csv_columns`).
    SignalError
        Missing columns, a unit that looks wrong (:func:`check_units`),
        fewer than 2 valid samples of a canonical quantity, several rides.
    """
    # Deferred: onboard.decoded_csv builds on this module.
    from onboard.decoded_csv import read_decoded_rides

    decoded = read_decoded_rides(path, fs_hz=fs_hz, max_gap_s=max_gap_s,
                                 gps_max_gap_s=gps_max_gap_s)
    if len(decoded.rides) > 1:
        raise SignalError(
            f"{path}: holds {len(decoded.rides)} rides (no data for more than {RIDE_GAP_S:g} s "
            "between them); read them one by one with onboard.decoded_csv.read_decoded_rides "
            "(onboard classify writes one classified log per ride)")
    return decoded.rides[0].signals()


def write_decoded_csv(path: str | Path, signals: UniformSignals) -> None:
    """Write uniform signals as a decoded-signal CSV (``t_s`` first, then canonical, then extra).

    Every grid row is written, NaN as ``nan``; values with 17 significant
    digits, so reading the file back at the same ``fs_hz`` gives the same
    samples bitwise (the NaN ones then count as rejected, and gaps are not
    recorded in the file).
    """
    columns = {"t_s": signals.t_s}
    columns |= {q: signals.channel(q) for q in CANONICAL}
    columns |= {q: signals.extra[q] for q in OPTIONAL if q in signals.extra}
    write_csv_columns(path, columns, fmt="%.17g")

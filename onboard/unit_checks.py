"""Whole-file checks that decoded signals are in SI units: :func:`check_units`.

Unit checks look at the raw values of a whole file,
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

Used by the decoded-signal CSV reader (:mod:`onboard.decoded_csv`) and the
CAN ride session (:mod:`onboard.can.session`, over a window of raw values);
:mod:`onboard.signals` re-exports :func:`check_units`.

Imports numpy, :mod:`onboard.errors` and :mod:`onboard.resample`.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from onboard.errors import SignalError
from onboard.resample import GPS, STANDSTILL_MPS

__all__ = ["check_units"]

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

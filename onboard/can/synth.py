"""A simulated motorcycle's CAN bus: a synthetic ride as frames of the demo DBC.

:func:`ride_frames` turns a :class:`onboard.simulation.ride.SyntheticRide` into the
frames the demo bus (``onboard/data/demo.dbc``) would carry, encoded with
the same DBC metadata the decoder uses (:func:`onboard.can.layout.insert_raw`):

=================  ========  =================================================
message            rate      content
=================  ========  =================================================
``Suspension``     200 Hz    front and rear travel (mm), a 4-bit counter
``WheelSpeed``     100 Hz    vehicle, front and rear wheel speed (km/h)
``Imu``            100 Hz    roll (= lean) angle, lateral acceleration
``Gnss``           30 Hz     pages 0/1/2: latitude, longitude, altitude
``VehicleStatus``  10 Hz     ignition on, then ``ignition_off_s`` of "off"
=================  ========  =================================================

Each message is sent with a fixed small latency after the sample it carries
(0.1-0.9 ms, different per message, as separate ECUs would), so the decoded
quantities have their own time stamps. Positions integrate the heading from
the curvature the lean implies (``c = g tan(phi) / v^2``) from
``origin_deg``.

Imports numpy and :mod:`onboard` modules below it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from onboard.can.frames import FrameBatch
from onboard.can.layout import MessageLayout, insert_raw, message_layout
from onboard.constants import G_MPS2
from onboard.simulation.ride import SyntheticRide

__all__ = ["DEMO_RATES_HZ", "ride_frames"]

#: Send rate of each demo message, Hz.
DEMO_RATES_HZ: dict[str, float] = {"Suspension": 200.0, "WheelSpeed": 100.0, "Imu": 100.0,
                                   "Gnss": 30.0, "VehicleStatus": 10.0}
_LATENCY_S = {"Suspension": 0.0001, "WheelSpeed": 0.0003, "Imu": 0.0005, "Gnss": 0.0007,
              "VehicleStatus": 0.0009}
_EARTH_RADIUS_M = 6_371_008.8


def _raw(layout: MessageLayout, name: str, physical: np.ndarray) -> np.ndarray:
    """Physical values (DBC unit) to raw integers, clipped to the signal's range."""
    s = layout.signal(name)
    raw = np.rint((np.asarray(physical, dtype=np.float64) - s.offset) / s.scale)
    lo, hi = (-(1 << (s.length - 1)), (1 << (s.length - 1)) - 1) if s.signed else (
        0, (1 << s.length) - 1)
    return np.clip(raw, lo, hi).astype(np.int64)


def _positions(ride: SyntheticRide, origin_deg: tuple[float, float]
               ) -> tuple[np.ndarray, np.ndarray]:
    """Latitude and longitude (deg) at every sample of the ride."""
    v = ride.speed_mps
    with np.errstate(divide="ignore", invalid="ignore"):
        c = np.where(v > 1.0, G_MPS2 * np.tan(ride.lean_rad) / np.maximum(v, 1.0) ** 2, 0.0)
    ds = v / ride.fs_hz
    heading = np.cumsum(c * ds)  # rad, 0 = north, positive = right (east)
    north = np.cumsum(ds * np.cos(heading))
    east = np.cumsum(ds * np.sin(heading))
    lat0, lon0 = origin_deg
    lat = lat0 + np.degrees(north / _EARTH_RADIUS_M)
    lon = lon0 + np.degrees(east / (_EARTH_RADIUS_M * np.cos(np.radians(lat0))))
    return lat, lon


def ride_frames(ride: SyntheticRide, db: Any, *, start_s: float,
                origin_deg: tuple[float, float] = (47.2692, 11.4041),
                ignition_off_s: float = 1.0) -> FrameBatch:
    """All frames of ``ride`` on the demo bus, in time order.

    ``db``: the demo DBC (cantools database); ``start_s``: bus time of the
    ride's first sample (s, Unix time for a realistic log);
    ``ignition_off_s``: how long the ECU keeps sending "ignition off" after
    the ride.
    """
    fs = ride.fs_hz
    n = ride.speed_mps.size
    duration = n / fs
    lat, lon = _positions(ride, origin_deg)
    parts: list[tuple[np.ndarray, MessageLayout, np.ndarray]] = []

    def frames_of(name: str, stop_s: float = duration) -> tuple[MessageLayout, np.ndarray,
                                                                np.ndarray]:
        lay = message_layout(db.get_message_by_name(name))
        t = np.arange(0.0, stop_s - 1e-12, 1.0 / DEMO_RATES_HZ[name])
        idx = np.minimum(np.rint(t * fs).astype(np.int64), n - 1)
        return lay, t, idx

    lay, t, i = frames_of("Suspension")
    d = np.zeros((t.size, lay.length), np.uint8)
    insert_raw(d, lay.signal("FrontTravel"), _raw(lay, "FrontTravel", ride.susp_front_m[i] * 1e3))
    insert_raw(d, lay.signal("RearTravel"), _raw(lay, "RearTravel", ride.susp_rear_m[i] * 1e3))
    insert_raw(d, lay.signal("SuspCounter"), np.arange(t.size) % 16)
    parts.append((t, lay, d))

    lay, t, i = frames_of("WheelSpeed")
    d = np.zeros((t.size, lay.length), np.uint8)
    kmh = ride.speed_mps[i] * 3.6
    for s in ("VehicleSpeed", "FrontWheelSpeed", "RearWheelSpeed"):
        insert_raw(d, lay.signal(s), _raw(lay, s, kmh))
    insert_raw(d, lay.signal("WheelSpeedCounter"), np.arange(t.size) % 16)
    parts.append((t, lay, d))

    lay, t, i = frames_of("Imu")
    d = np.zeros((t.size, lay.length), np.uint8)
    insert_raw(d, lay.signal("RollAngle"), _raw(lay, "RollAngle", np.degrees(ride.lean_rad[i])))
    insert_raw(d, lay.signal("LatAccel"),
               _raw(lay, "LatAccel", G_MPS2 * np.tan(ride.lean_rad[i])))
    insert_raw(d, lay.signal("ImuCounter"), np.arange(t.size) % 16)
    parts.append((t, lay, d))

    lay, t, i = frames_of("Gnss")
    d = np.zeros((t.size, lay.length), np.uint8)
    page = np.arange(t.size) % 3
    insert_raw(d, lay.signal("GnssPage"), page)
    insert_raw(d, lay.signal("GnssFix"), np.ones(t.size, np.int64))
    for p, sig, values in ((0, "Latitude", lat[i]), (1, "Longitude", lon[i]),
                           (2, "Altitude", np.full(t.size, 574.0))):
        rows = page == p
        sub = d[rows]
        insert_raw(sub, lay.signal(sig), _raw(lay, sig, values[rows]))
        if p == 2:
            insert_raw(sub, lay.signal("Satellites"), np.full(sub.shape[0], 11))
        d[rows] = sub
    parts.append((t, lay, d))

    lay, t, i = frames_of("VehicleStatus", duration + ignition_off_s)
    d = np.zeros((t.size, lay.length), np.uint8)
    on = t < duration
    v = ride.speed_mps[i]
    insert_raw(d, lay.signal("Ignition"), on.astype(np.int64))
    insert_raw(d, lay.signal("Gear"), np.where(v > 0.5, np.clip(v // 8 + 1, 1, 6), 0))
    insert_raw(d, lay.signal("EngineSpeed"),
               _raw(lay, "EngineSpeed", np.where(on, 1200.0 + 120.0 * v, 0.0)))
    insert_raw(d, lay.signal("CoolantTemp"), _raw(lay, "CoolantTemp", np.full(t.size, 88.0)))
    parts.append((t, lay, d))

    times = np.concatenate([start_s + t + _LATENCY_S[lay.name] for t, lay, _ in parts])
    ids = np.concatenate([np.full(t.size, lay.frame_id, np.uint32) for t, lay, _ in parts])
    ext = np.concatenate([np.full(t.size, lay.is_extended) for t, lay, _ in parts])
    dlc = np.concatenate([np.full(t.size, lay.length, np.uint8) for t, lay, _ in parts])
    data = np.concatenate([np.pad(d, ((0, 0), (0, 8 - d.shape[1]))) for _, _, d in parts])
    order = np.argsort(times, kind="stable")
    return FrameBatch(times[order], ids[order], ext[order], dlc[order], data[order],
                      np.zeros(times.size, np.uint8))

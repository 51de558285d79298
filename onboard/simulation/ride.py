"""Synthetic rides with a known answer: the half-vehicle on an ISO 8608 road.

For tests, benchmarks, the demo and ``motoprofile onboard simulate``: a road
of known class per metre (:mod:`onboard.simulation.road`), a speed profile,
and the time-domain response of the half-vehicle sampled like a CAN log (100
or 200 Hz, 0.1 mm quantisation, sensor noise), with the true class of every
second. :func:`scenario_ride` makes a whole ride from :class:`Leg` s (road
class, speed, curves), standstill to standstill; :class:`SyntheticRide` is
what :mod:`onboard.can.synth` turns into CAN frames.

The response is simulated in modal coordinates of the delay-free state
space (:func:`onboard.transfer.half_vehicle_matrices`), each mode
discretised exactly for a piecewise-linear input (first-order hold) and run
with ``scipy.signal.lfilter`` at ``sim_fs_hz``; front and rear tyres see the
road at ``x(t)`` and ``x(t) - p``, so the wheelbase delay is exact at any
speed, accelerating or not. Sensors then sample without an anti-aliasing
filter, like most suspension potentiometers on a CAN bus.

Imports numpy, scipy and :mod:`onboard` modules below it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import lfilter

from onboard.constants import G_MPS2
from onboard.errors import ConfigError
from onboard.signals import UniformSignals
from onboard.simulation.road import Road, piecewise_road
from onboard.transfer import half_vehicle_matrices
from onboard.vehicle import Vehicle

__all__ = [
    "Leg",
    "SyntheticRide",
    "random_speed_profile",
    "scenario_ride",
    "simulate_ride",
    "speed_ramps",
    "travel_response_time",
]


def speed_ramps(points: Sequence[tuple[float, float]], fs_hz: float) -> np.ndarray:
    """A speed profile in m/s through ``(t_s, speed_mps)`` points, linear in between."""
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2 or np.any(np.diff(pts[:, 0]) <= 0):
        raise ConfigError("speed points must be (t_s, speed_mps) pairs with increasing t_s")
    t = np.arange(0.0, pts[-1, 0], 1.0 / fs_hz)
    return np.interp(t, pts[:, 0], pts[:, 1])


def travel_response_time(vehicle: Vehicle, u_front_m: np.ndarray, u_rear_m: np.ndarray,
                         fs_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Suspension compression (m, at the sensors) for road inputs under each tyre.

    Exact for inputs linear between samples; the system starts in static
    equilibrium with the first input values.
    """
    ss = half_vehicle_matrices(vehicle)
    lam, vec = np.linalg.eig(ss.a)
    beta = np.linalg.solve(vec, ss.b)  # (8, 2) modal input matrix
    cv = ss.c @ vec  # outputs from modal coordinates, (2, 8)
    h = 1.0 / fs_hz
    e = np.exp(lam * h)
    i0 = (e - 1.0) / lam
    i1 = (e - 1.0 - lam * h) / (lam**2 * h)
    u = np.vstack([u_front_m, u_rear_m])  # (2, n)
    y = np.zeros((2, u.shape[1]))
    for k in range(lam.size):
        w = beta[k] @ u
        b = np.array([i1[k], i0[k] - i1[k]])
        a = np.array([1.0, -e[k]])
        # Start in the steady state of the first input, q = -w0 / lambda; with
        # lfilter's transposed direct form y[0] = b0 w[0] + zi.
        q0 = -w[0] / lam[k]
        q = lfilter(b, a, w, zi=np.array([q0 - b[0] * w[0]]))[0]
        y += np.real(np.outer(cv[:, k], q))
    return y[0], y[1]


@dataclass(frozen=True)
class SyntheticRide:
    """A simulated ride sampled like a CAN log, with the truth beside it.

    Signal arrays are uniform at ``fs_hz`` from ``t = 0``; ``true_class``
    holds the road class (0..7) under the front wheel at the middle of each
    whole second, -1 where the bike stands (mean speed below 2.5 m/s).
    """

    fs_hz: float
    speed_mps: np.ndarray
    susp_front_m: np.ndarray
    susp_rear_m: np.ndarray
    lean_rad: np.ndarray
    true_class: np.ndarray
    distance_m: np.ndarray = field(repr=False)
    road: Road = field(repr=False)

    @property
    def t_s(self) -> np.ndarray:
        """Sample times in s."""
        return np.arange(self.speed_mps.size) / self.fs_hz

    def signals(self) -> UniformSignals:
        """The sensor channels as :class:`onboard.signals.UniformSignals` from t = 0."""
        return UniformSignals(fs_hz=self.fs_hz, t0_s=0.0, speed_mps=self.speed_mps,
                              susp_front_m=self.susp_front_m, susp_rear_m=self.susp_rear_m,
                              lean_rad=self.lean_rad)


def simulate_ride(vehicle: Vehicle, road: Road, speed_mps: np.ndarray, fs_hz: float = 200.0,
                  *, sim_fs_hz: float = 1000.0, seed: int = 0, quantisation_m: float = 1e-4,
                  noise_m: float = 5e-5, speed_quantisation_mps: float = 0.01,
                  static_sag_m: tuple[float, float] = (0.045, 0.055),
                  curvature_1pm: np.ndarray | None = None,
                  start_m: float | None = None) -> SyntheticRide:
    """Ride ``road`` with a speed profile and sample the sensors like a CAN log.

    Parameters
    ----------
    vehicle:
        The model that produces the response (may differ from the
        classifier's, to test model mismatch).
    road:
        The road; the front wheel starts at ``start_m`` (default: the
        wheelbase, so the rear wheel starts on the road).
    speed_mps:
        Speed at ``sim_fs_hz`` (m/s, >= 0); its length sets the duration.
    fs_hz:
        Output sample rate in Hz; ``sim_fs_hz`` must be an integer multiple.
    quantisation_m, noise_m:
        Sensor resolution (0.1 mm) and rms white noise (m) of the travel signals.
    curvature_1pm:
        Optional path curvature at ``sim_fs_hz`` (1/m, positive right);
        the lean angle is the steady-state ``atan(v^2 c / g)``.
    """
    ratio = sim_fs_hz / fs_hz
    if abs(ratio - round(ratio)) > 1e-9 or ratio < 1:
        raise ConfigError("sim_fs_hz must be an integer multiple of fs_hz")
    step = round(ratio)
    v = np.asarray(speed_mps, dtype=np.float64)
    if v.ndim != 1 or v.size < 2 or np.any(~np.isfinite(v)) or np.any(v < 0):
        raise ConfigError("speed profile must be a finite, non-negative 1-D array")
    p = vehicle.wheelbase_m
    s0 = p if start_m is None else start_m
    # Trapezoidal position: exact for a piecewise-linear speed.
    x = s0 + np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) / sim_fs_hz)])
    if x[-1] > road.length_m:
        raise ConfigError(f"the ride needs {x[-1]:.0f} m of road, the road has "
                          f"{road.length_m:.0f} m")
    uf = road.elevation_m(x)
    ur = road.elevation_m(x - p)
    comp_f, comp_r = travel_response_time(vehicle, uf, ur, sim_fs_hz)
    rng = np.random.default_rng(seed + 7919)
    sl = slice(0, None, step)

    def sensor(sig: np.ndarray, sag: float) -> np.ndarray:
        out = sig[sl] + sag + rng.normal(0.0, noise_m, size=sig[sl].size)
        return np.round(out / quantisation_m) * quantisation_m if quantisation_m > 0 else out

    sf = sensor(comp_f, static_sag_m[0])
    sr = sensor(comp_r, static_sag_m[1])
    vs = v[sl]
    vq = np.round(vs / speed_quantisation_mps) * speed_quantisation_mps if (
        speed_quantisation_mps > 0) else vs
    if curvature_1pm is None:
        lean = np.zeros_like(vs)
    else:
        c = np.asarray(curvature_1pm, dtype=np.float64)[sl]
        lean = np.arctan(vs**2 * c / G_MPS2)
    n_sec = vs.size // int(fs_hz)
    per = int(fs_hz)
    mid = (np.arange(n_sec) * per + per // 2) * step
    truth = road.class_at(x[mid]).astype(np.int16)
    mean_v = vs[: n_sec * per].reshape(n_sec, per).mean(axis=1)
    truth[mean_v < 2.5] = -1
    dist = x[sl] - s0
    return SyntheticRide(fs_hz=fs_hz, speed_mps=vq, susp_front_m=sf, susp_rear_m=sr,
                         lean_rad=lean, true_class=truth, distance_m=dist, road=road)


def random_speed_profile(rng: np.random.Generator, duration_s: float,
                         sim_fs_hz: float = 1000.0) -> np.ndarray:
    """Holds of 5-20 s at 3-55 m/s joined by 0.5-3 m/s^2 accelerations and brakings."""
    t, v = 0.0, float(rng.uniform(5, 30))
    points = [(0.0, v)]
    while t < duration_s:
        t += float(rng.uniform(5, 20))
        points.append((t, v))
        new = float(rng.uniform(3, 55))
        t += abs(new - v) / float(rng.uniform(0.5, 3.0)) + 1e-3
        v = new
        points.append((t, v))
    return speed_ramps(points, sim_fs_hz)[: int(duration_s * sim_fs_hz)]


@dataclass(frozen=True)
class Leg:
    """A stretch of a scenario: road class, cruising speed and curviness.

    ``curve_radius_m``: radius of the curves on this leg (None = straight);
    curves of ``curve_length_m`` alternate left and right every
    ``curve_spacing_m``.
    """

    length_m: float
    road_class: str
    speed_mps: float
    curve_radius_m: float | None = None
    curve_length_m: float = 120.0
    curve_spacing_m: float = 350.0


def scenario_ride(vehicle: Vehicle, legs: Sequence[Leg], *, fs_hz: float = 200.0,
                  seed: int = 0, accel_mps2: float = 1.5, brake_mps2: float = 2.5,
                  lat_accel_mps2: float = 4.0, stop_s: float = 3.0) -> SyntheticRide:
    """A ride from standstill to standstill over ``legs``, with curves and braking.

    The speed follows each leg's cruising speed, limited in curves to
    ``sqrt(lat_accel / c)`` and by the acceleration and braking limits
    (forward/backward passes over distance); the bike stands ``stop_s`` at
    both ends. Lean follows the curvature (steady state).
    """
    ds = 0.25
    total = float(sum(leg.length_m for leg in legs))
    s = np.arange(0.0, total + ds, ds)
    ends = np.cumsum([leg.length_m for leg in legs])
    which = np.minimum(np.searchsorted(ends, s, side="right"), len(legs) - 1)
    v_target = np.array([legs[i].speed_mps for i in which])
    curv = np.zeros_like(s)
    starts = ends - np.array([leg.length_m for leg in legs])
    for i, leg in enumerate(legs):
        if leg.curve_radius_m is None:
            continue
        k = 0
        c0 = starts[i] + leg.curve_spacing_m / 2
        while c0 + leg.curve_length_m < ends[i]:
            sel = (s >= c0) & (s < c0 + leg.curve_length_m)
            # Trapezoid: a third in, a third at full curvature, a third out.
            x = (s[sel] - c0) / leg.curve_length_m
            shape = np.clip(np.minimum(x, 1 - x) * 3.0, 0.0, 1.0)
            curv[sel] = (1 if k % 2 == 0 else -1) * shape / leg.curve_radius_m
            c0 += leg.curve_spacing_m
            k += 1
    with np.errstate(divide="ignore"):
        v_target = np.minimum(v_target, np.sqrt(lat_accel_mps2 / np.abs(curv)))
    v2 = v_target**2
    v2[0] = v2[-1] = 0.0
    for i in range(1, v2.size):  # acceleration limit
        v2[i] = min(v2[i], v2[i - 1] + 2 * accel_mps2 * ds)
    for i in range(v2.size - 2, -1, -1):  # braking limit
        v2[i] = min(v2[i], v2[i + 1] + 2 * brake_mps2 * ds)
    v = np.sqrt(v2)
    # Time along the path, then speed and curvature at the simulation rate.
    v_mid = np.maximum(0.5 * (v[1:] + v[:-1]), 1e-3)
    t_of_s = np.concatenate([[0.0], np.cumsum(ds / v_mid)]) + stop_s
    sim_fs = 1000.0
    t = np.arange(0.0, t_of_s[-1] + stop_s, 1.0 / sim_fs)
    s_t = np.interp(t, t_of_s, s)
    speed = np.interp(s_t, s, v)
    speed[(t < stop_s) | (t > t_of_s[-1])] = 0.0
    road = piecewise_road([(leg.length_m, leg.road_class) for leg in legs[:-1]]
                          + [(legs[-1].length_m + 20.0, legs[-1].road_class)], seed=seed)
    return simulate_ride(vehicle, road, speed, fs_hz=fs_hz, sim_fs_hz=sim_fs, seed=seed,
                         curvature_1pm=np.interp(s_t, s, curv), start_m=0.0)

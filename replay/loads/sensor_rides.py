"""Rides of the nonlinear load model sampled like a CAN log, with the truth beside them.

The onboard classifier inverts a *linear* half-vehicle; a real bike has
asymmetric, digressive dampers, tyres that envelop the road and lift off,
gravity and pitch under braking. To check the classifier against that, these
rides come from the nonlinear model of :mod:`replay.loads.model` (table
dampers, tandem-cam tyres, lift-off, longitudinal load transfer) and are
sampled the way a motorcycle's bus carries them: suspension travel at
``fs_hz`` (default 50 Hz) quantised to ``travel_quantisation_m`` (1 mm),
speed as a message at ``speed_message_hz`` (10 Hz, held between messages)
quantised to 0.01 m/s. The truth is the ISO 8608 class of the road under the
front wheel at the middle of each second.

:func:`mixed_road_ride` builds the rides of the classifier's damper tests and
benchmark: stretches of 150-600 m of classes A-E at the centre of their class,
each ridden at a speed a rider would choose there (A 30, B 25, C 18, D 12,
E 7 m/s, thesis Table 4.5's expert limits scaled down for the rough classes),
joined by accelerations of 1.5 m/s^2 and brakings of 2.5 m/s^2.
:data:`MOTORCYCLE_DAMPERS` are four characteristics of the kind motorcycle
dampers have, reduced to wheel travel for the default bike (rear = 1.25 x
front): rebound two to three times compression, and digressive past a
knee of 0.05-0.12 m/s (the bleed-and-shim-stack shape).

Imports numpy, :mod:`onboard` and :mod:`replay`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from onboard.dampers import DamperCurve
from onboard.simulation.road import ClassLayout
from replay.loads.model import LoadModel, LoadTimeFunctions, simulate_loads
from replay.road import RoadGenerator, RoadSettings

__all__ = [
    "CLASS_SPEEDS_MPS",
    "MOTORCYCLE_DAMPERS",
    "SensorRide",
    "digressive_damper",
    "mixed_road_ride",
    "sample_like_can",
]

#: Cruising speed per class index in m/s (A..E).
CLASS_SPEEDS_MPS: dict[int, float] = {0: 30.0, 1: 25.0, 2: 18.0, 3: 12.0, 4: 7.0}


def digressive_damper(compression: tuple[float, float, float],
                      rebound: tuple[float, float, float]) -> DamperCurve:
    """A two-slope characteristic per direction: ``(low_nspm, knee_mps, high_nspm)``.

    Linear at ``low`` up to the knee, at ``high`` after it; table to 1.5 m/s.
    """
    lo_c, knee_c, hi_c = compression
    lo_r, knee_r, hi_r = rebound
    v = (-1.5, -knee_r, 0.0, knee_c, 1.5)
    f = (-(lo_r * knee_r + hi_r * (1.5 - knee_r)), -lo_r * knee_r, 0.0, lo_c * knee_c,
         lo_c * knee_c + hi_c * (1.5 - knee_c))
    return DamperCurve(v, f)


def _pair(compression: tuple[float, float, float],
          rebound: tuple[float, float, float]) -> tuple[DamperCurve, DamperCurve]:
    def rear(t: tuple[float, float, float]) -> tuple[float, float, float]:
        return (1.25 * t[0], t[1], 1.25 * t[2])

    return digressive_damper(compression, rebound), digressive_damper(rear(compression),
                                                                      rear(rebound))


MOTORCYCLE_DAMPERS: dict[str, tuple[DamperCurve, DamperCurve]] = {
    "asymmetric": _pair((520.0, 0.1, 520.0), (1300.0, 0.1, 1300.0)),
    "digressive": _pair((1600.0, 0.1, 500.0), (1600.0, 0.1, 500.0)),
    "asymmetric-digressive": _pair((1000.0, 0.12, 350.0), (2400.0, 0.12, 800.0)),
    "strongly-digressive": _pair((2000.0, 0.05, 300.0), (3500.0, 0.05, 600.0)),
}
"""Front and rear damper tables (wheel travel, compression positive) by name."""


@dataclass(frozen=True)
class SensorRide:
    """Signals at ``fs_hz`` as the bus carries them, and the truth per whole second.

    ``true_class`` 0..7 under the front wheel at mid-second; ``near_change``
    True for seconds within 3 s of a class change (the classifier's 4 s
    window straddles it there).
    """

    fs_hz: float
    speed_mps: np.ndarray
    susp_front_m: np.ndarray
    susp_rear_m: np.ndarray
    true_class: np.ndarray
    near_change: np.ndarray
    loads: LoadTimeFunctions = field(repr=False)


def sample_like_can(res: LoadTimeFunctions, fs_hz: float, *,
                    travel_quantisation_m: float = 1e-3, speed_message_hz: float = 10.0,
                    speed_quantisation_mps: float = 0.01
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Speed and travel of a simulation at ``fs_hz`` as a bus would carry them.

    ``res`` must have been simulated at ``fs_hz`` (``out_fs_hz``). Travel is
    rounded to ``travel_quantisation_m``; the speed is sent every
    ``1 / speed_message_hz`` s and held until the next message.
    """
    c = res.columns
    if abs(res.fs_hz - fs_hz) > 1e-9:
        raise ValueError(f"simulate at {fs_hz} Hz to sample at {fs_hz} Hz")
    per = round(fs_hz / speed_message_hz)
    speed = np.repeat(c["speed_mps"][::per], per)[: c["speed_mps"].size]
    if speed_quantisation_mps > 0:
        speed = np.round(speed / speed_quantisation_mps) * speed_quantisation_mps
    q = travel_quantisation_m
    front, rear = c["susp_front_m"], c["susp_rear_m"]
    if q > 0:
        front, rear = np.round(front / q) * q, np.round(rear / q) * q
    return speed, front, rear


def mixed_road_ride(model: LoadModel, seed: int, duration_s: float = 300.0, *,
                    fs_hz: float = 50.0, travel_quantisation_m: float = 1e-3,
                    speed_message_hz: float = 10.0) -> SensorRide:
    """A ride over stretches of classes A-E at rider-like speeds (module docstring)."""
    rng = np.random.default_rng(seed)
    segments: list[tuple[int, float]] = []
    total = 0.0
    while total < duration_s * 25.0 + 600.0:
        cls, length = int(rng.integers(0, 5)), float(rng.uniform(150.0, 600.0))
        if segments and segments[-1][0] == cls:
            continue
        segments.append((cls, length))
        total += length
    bounds = np.concatenate([[0.0], np.cumsum([length for _, length in segments])])
    layout = ClassLayout(bounds, np.array([c for c, _ in segments]))
    settings = RoadSettings(method="fft", ds_m=0.05)
    z = RoadGenerator(layout, settings, seed=seed).elevation_m()
    s = np.arange(z.size) * settings.ds_m
    # Speed over distance: each stretch's speed, accelerating at 1.5 m/s^2 and
    # braking at 2.5 m/s^2 before a slower stretch (forward/backward passes).
    ds = 1.0
    grid = np.arange(0.0, bounds[-1], ds)
    v2 = np.array([CLASS_SPEEDS_MPS[c] for c, _ in segments])[layout.segment_at(grid)] ** 2
    for i in range(1, v2.size):
        v2[i] = min(v2[i], v2[i - 1] + 2.0 * 1.5 * ds)
    for i in range(v2.size - 2, -1, -1):
        v2[i] = min(v2[i], v2[i + 1] + 2.0 * 2.5 * ds)
    v = np.sqrt(v2)
    t_of_s = np.concatenate([[0.0], np.cumsum(ds / (0.5 * (v[1:] + v[:-1])))])
    t = np.arange(0.0, duration_s, 0.1)
    speed = np.interp(np.interp(t, t_of_s, grid), grid, v)
    res = simulate_loads(model, s, z, t, speed, out_fs_hz=fs_hz)
    sp, front, rear = sample_like_can(res, fs_hz, travel_quantisation_m=travel_quantisation_m,
                                      speed_message_hz=speed_message_hz)
    n_sec = sp.size // round(fs_hz)
    c = res.columns
    x_front = np.interp(np.arange(n_sec) + 0.5, c["t_s"], c["s_m"]) + model.vehicle.wheelbase_m
    truth = layout.class_at(x_front).astype(np.int8)
    change = np.flatnonzero(np.diff(truth)) + 1  # first second of each new class
    near = np.zeros(n_sec, dtype=bool)
    for k in change:
        near[max(0, k - 3): k + 3] = True
    return SensorRide(fs_hz=fs_hz, speed_mps=sp, susp_front_m=front, susp_rear_m=rear,
                      true_class=truth, near_change=near, loads=res)

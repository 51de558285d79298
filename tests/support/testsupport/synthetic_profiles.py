"""Synthetic customer profiles with a known answer, for tests and benchmarks.

:func:`synthetic_profile` makes a ``motoprofile.customer-profile/1`` of
logs of ``log_km`` kilometres each: per-second records whose speed wanders
between 8 and 35 m/s, road classes held for 10-120 s (mostly B and C, some
A, D and E), and curves every 100-800 m, 40-300 m long, with maximum
curvature 0.004-0.06 1/m and a mean between 0.55 and 0.95 of it. Nothing is
measured: the numbers are only plausible, and reproducible from ``seed``.

Test support, not shipped in the wheel (it was ``replay.synthetic``).
Imports numpy, the standard library and :mod:`onboard` (profile schema).
"""

from __future__ import annotations

from datetime import UTC, datetime, timedelta

import numpy as np

from onboard.classified_log import LogHistograms, SecondRecord
from onboard.curves import Curve
from onboard.customer_profile import CustomerProfile, LogSummary
from onboard.histograms import HistogramTable
from onboard.iso8608 import CLASSES

__all__ = ["synthetic_profile"]

_CLASS_WEIGHTS = np.array([0.15, 0.35, 0.3, 0.15, 0.05])


def _log(rng: np.random.Generator, length_m: float, t_off: float, d_off: float
         ) -> tuple[list[SecondRecord], list[Curve], float, float]:
    seconds: list[SecondRecord] = []
    v = float(rng.uniform(10, 25))
    cls = "B"
    hold = 0
    s = 0.0
    t = 0.0
    while s < length_m:
        if hold <= 0:
            cls = CLASSES[int(rng.choice(5, p=_CLASS_WEIGHTS))]
            hold = int(rng.integers(10, 120))
        hold -= 1
        v = float(np.clip(v + rng.normal(0, 1.0), 8, 35))
        seconds.append(SecondRecord(t_s=t_off + t, distance_m=v, speed_mps=v, road_class=cls))
        s += v
        t += 1.0
    curves: list[Curve] = []
    pos = float(rng.uniform(50, 400))
    while pos < s - 400:
        ln = float(rng.uniform(40, 300))
        peak = float(rng.uniform(0.004, 0.06))
        mean = peak * float(rng.uniform(0.55, 0.95))
        start_t = pos / s * t
        curves.append(Curve(t_off + start_t, t_off + start_t + ln / 15.0, d_off + pos, ln, mean,
                            peak, "left" if rng.random() < 0.5 else "right", 15.0, 0.3))
        pos += ln + float(rng.uniform(100, 800))
    return seconds, curves, t, s


def synthetic_profile(length_km: float, *, seed: int = 0, log_km: float = 100.0,
                      vehicle_id: str = "synthetic-customer") -> CustomerProfile:
    """A customer profile of about ``length_km`` km in logs of ``log_km`` km (see the module)."""
    rng = np.random.default_rng(seed)
    logs, seconds, curves = [], [], []
    t_off = d_off = 0.0
    start = datetime(2026, 5, 1, 8, 0, tzinfo=UTC)
    total = length_km * 1000.0
    k = 0
    while d_off < total - 1.0:
        length = min(log_km * 1000.0, total - d_off)
        recs, cs, dur, dist = _log(rng, length, t_off, d_off)
        logs.append(LogSummary(f"log-{k:04d}", start + timedelta(days=k), dur, dist, t_off,
                               d_off, len(recs)))
        seconds += recs
        curves += cs
        t_off += dur
        d_off += dist
        k += 1
    hist = LogHistograms(vertical=HistogramTable.total([], "vertical"),
                         lateral=HistogramTable.total([], "lateral"))
    return CustomerProfile(vehicle_id, tuple(logs), tuple(seconds), tuple(curves), hist)

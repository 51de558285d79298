"""Longitudinal acceleration of every second, from the speed signal alone.

The longitudinal histogram (:class:`onboard.histograms.LongitudinalHistogram`)
needs one acceleration per second of riding. Motorcycles without an inertial
measurement unit still have the wheel speed, so the acceleration is taken
from it: the least-squares slope of the speed samples of the second over
their times,

``a_k = sum (t_i - t_bar)(v_i - v_bar) / sum (t_i - t_bar)^2``

over the finite samples of second ``k`` (samples ``[k fs, (k+1) fs)``), in
m/s^2. For a speed that changes linearly within the second it is that
change per second exactly; it averages the speed sensor's noise and
quantisation (a 0.01 m/s step at 200 Hz adds about 0.003 m/s^2 of noise) and
needs no sample of the neighbouring seconds. The wheel speed is the road
speed while the tyre rolls: a wheel locked or spinning up gives the
acceleration of the wheel, which is what ABS and traction control are there
to keep close.

A second gets ``NaN`` when fewer than half of its samples are finite (a gap
of the speed signal) or the whole second is below :data:`MIN_SPEED_MPS`
(standstill: the histogram does not count it anyway). Values are rounded to
:data:`RESOLUTION_MPS2`, so a log is the same whatever chunks its samples came
in.

Streaming: :meth:`LongitudinalEstimator.push` any chunks, then
:meth:`~LongitudinalEstimator.finish`; concatenated output equals one push of
the whole signal (each second is computed from its own samples by the same
arithmetic). The partial last second is not reported.

Imports numpy and :mod:`onboard.errors` only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from onboard.errors import ConfigError, InputError

__all__ = ["MIN_SPEED_MPS", "RESOLUTION_MPS2", "AccelChunk", "LongitudinalEstimator",
           "second_accelerations"]

MIN_SPEED_MPS = 2.5
"""A second whose samples are all slower than this (m/s) gets no acceleration."""
RESOLUTION_MPS2 = 1e-3
"""Resolution of the per-second acceleration in m/s^2 (what the classified log keeps)."""


@dataclass(frozen=True, eq=False)
class AccelChunk:
    """Whole seconds released by a push: their index ``k`` (second ``k`` covers samples
    ``[k fs, (k+1) fs)``) and mean longitudinal acceleration in m/s^2 (NaN: none)."""

    second_index: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    accel_mps2: np.ndarray = field(default_factory=lambda: np.zeros(0))


def second_accelerations(speed_mps: np.ndarray, fs_hz: int) -> np.ndarray:
    """The acceleration (m/s^2) of every whole second of ``speed_mps`` (m/s at ``fs_hz``),
    by the rule of the module docstring; the trailing partial second is dropped."""
    per = int(fs_hz)
    v = np.asarray(speed_mps, dtype=np.float64)
    n = v.size // per
    if n == 0:
        return np.zeros(0)
    x = v[: n * per].reshape(n, per)
    ok = np.isfinite(x)
    t = np.broadcast_to(np.arange(per, dtype=np.float64) / per, x.shape)
    m = ok.sum(axis=1)
    safe_m = np.maximum(m, 1)
    vv = np.where(ok, x, 0.0)
    tt = np.where(ok, t, 0.0)
    t_bar = tt.sum(axis=1) / safe_m
    v_bar = vv.sum(axis=1) / safe_m
    dt = np.where(ok, t - t_bar[:, None], 0.0)
    sxx = (dt * dt).sum(axis=1)
    sxy = (dt * (vv - v_bar[:, None])).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        a = sxy / sxx
    moving = np.where(ok, x, 0.0).max(axis=1, initial=0.0) >= MIN_SPEED_MPS
    good = (2 * m >= per) & (m >= 2) & moving & (sxx > 0)
    a = np.where(good, a, np.nan)
    return np.round(a, 3)  # RESOLUTION_MPS2


class LongitudinalEstimator:
    """Streaming per-second acceleration of a speed signal (see the module docstring).

    ``fs_hz`` must be a whole number of samples per second.
    """

    def __init__(self, fs_hz: float) -> None:
        if not isinstance(fs_hz, int | float) or not fs_hz >= 2 or fs_hz != int(fs_hz):
            raise ConfigError(f"longitudinal estimator: fs_hz must be a whole number of "
                              f"samples per second >= 2, got {fs_hz!r}")
        self._fs = int(fs_hz)
        self._tail = np.zeros(0)
        self._next = 0
        self._finished = False

    def push(self, speed_mps: np.ndarray) -> AccelChunk:
        """Feed speed samples (m/s); return the seconds they completed."""
        if self._finished:
            raise InputError("longitudinal estimator: push after finish; create a new one")
        v = np.concatenate([self._tail, np.asarray(speed_mps, dtype=np.float64).ravel()])
        n = v.size // self._fs
        self._tail = v[n * self._fs:]
        a = second_accelerations(v[: n * self._fs], self._fs)
        k = np.arange(self._next, self._next + n, dtype=np.int64)
        self._next += n
        return AccelChunk(k, a)

    def finish(self) -> AccelChunk:
        """End of stream: nothing more is released (the partial second is not reported)."""
        self._finished = True
        return AccelChunk()

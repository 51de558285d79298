"""Speed profiles of a rider on a virtual track (thesis Section 4.2.4).

Limits (at each point ``s_i = i ds`` of a distance grid, ``ds`` = 1 m by
default):

- ``v_max,c = sqrt(g_th g / c)`` (Eq. 4.12) and ``v_max,r = v(r)`` (Table
  4.5), ``v_max,s = min(v_max,c, v_max,r)``. To hold between the grid points
  too, ``c`` at point ``i`` is the largest ``|c(s)|`` and ``r`` the roughest
  class anywhere on the two steps ``[s_(i-1), s_(i+1)]`` touching the point.
- Constant acceleration ``a = (v_(i+1)^2 - v_i^2) / (2 ds)`` on each step,
  with the friction circle of Eq. 4.13 at both ends of the step:
  ``a^2 + (v_i^2 c_i)^2 <= R^2`` and ``a^2 + (v_(i+1)^2 c_(i+1))^2 <= R^2``
  (``R`` the rider's gg radius), plus the rider's optional acceleration and
  braking caps.

Because ``v^2`` is linear along a step and ``|c(s)|`` is at most
``min(c_i, c_(i+1))`` inside it, the lateral acceleration inside a step never
exceeds its larger end value: the limits and the friction circle hold
everywhere along the continuous profile, not only at the grid points.

The profile (:func:`max_speed_profile`) is the thesis' step-back result
computed as a forward-backward pass on ``u = v^2``: the forward pass takes
at each step the highest ``u`` reachable from the previous point under the
limits above (a closed-form root, see :func:`_forward`), the backward pass
does the same for braking, starting from the forward result. Where both ends
of the step are on straights (``c = 0``) the step limit does not depend on
the speed, and a whole straight is one cumulative minimum; only steps that
touch a curve run in a Python loop. The result never exceeds ``v_max,s``,
and every step satisfies the friction circle at both ends.

Why a grip limit: with constant acceleration over a step and the circle at
its start, a faster start leaves less grip to accelerate, and once the
lateral acceleration ``v^2 c`` is within a factor ``1 / sqrt(1 + (2 ds c)^2)``
of the circle's radius the speed reachable at the next point *falls* as the
start speed rises. There, two feasible profiles can cross (one faster at
point ``i``, the other at ``i + 1``), no pointwise-maximal profile exists, and
the thesis' step-back result depends on the order of its corrections. So
the speed is also kept at or below ``v_max,g = sqrt(R / (c sqrt(1 + (2 ds
c)^2)))`` (:func:`grip_limit_mps`): at most 0.02 % below the circle's own
limit ``sqrt(R / c)`` for ``c <= 0.01`` 1/m at ``ds = 1`` m, 0.5 % at
``c = 0.1`` 1/m, vanishing as ``ds -> 0``. Below it every step limit rises
with the speed it starts from, so the forward-backward result is the
pointwise-maximal feasible profile and equals the step-back result. The first point
starts at ``v_max,s`` (the thesis: no earlier step to accelerate from); the
last point is free.

Time along the profile: ``dt_i = 2 ds / (v_i + v_(i+1))`` (exact for
constant acceleration); :func:`resample` gives 10 Hz samples.

Imports numpy, :mod:`replay` modules (trajectory, riders),
:mod:`onboard.simulation.road` (the road layout) and :mod:`onboard.errors`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from onboard.errors import ConfigError
from onboard.simulation.road import ClassLayout
from replay.riders import Rider
from replay.trajectory import Trajectory

__all__ = [
    "DEFAULT_SPEED_DS_M",
    "SpeedLimits",
    "SpeedProfile",
    "TimeSeries",
    "friction_use",
    "grip_limit_mps",
    "max_speed_profile",
    "resample",
    "speed_limits",
    "speed_profile",
]

#: Distance grid of the speed profile, m.
DEFAULT_SPEED_DS_M = 1.0


@dataclass(frozen=True, eq=False)
class SpeedLimits:
    """Limits of a rider on a track, at the grid points ``s_m``.

    ``curvature_1pm`` is the magnitude used by the limits (the largest on the
    two steps touching each point); speeds in m/s, ``v_max_c_mps`` infinite
    where the track is straight.
    """

    s_m: np.ndarray
    curvature_1pm: np.ndarray
    v_max_c_mps: np.ndarray
    v_max_r_mps: np.ndarray

    @property
    def v_max_s_mps(self) -> np.ndarray:
        """``min(v_max,c, v_max,r)`` in m/s."""
        return np.minimum(self.v_max_c_mps, self.v_max_r_mps)

    @property
    def ds_m(self) -> float:
        """Grid spacing in m."""
        return float(self.s_m[1] - self.s_m[0])


def _grid(length_m: float, ds_m: float) -> np.ndarray:
    if not (math.isfinite(ds_m) and ds_m > 0):
        raise ConfigError(f"speed grid spacing must be positive (m), got {ds_m!r}")
    steps = max(1, round(length_m / ds_m))
    return np.linspace(0.0, length_m, steps + 1)


def speed_limits(layout: ClassLayout, trajectory: Trajectory, rider: Rider,
                 ds_m: float = DEFAULT_SPEED_DS_M) -> SpeedLimits:
    """``v_max,c`` and ``v_max,r`` on a grid of ``round(L / ds_m)`` equal steps over the track."""
    s = _grid(layout.length_m, ds_m)
    ds = float(s[1] - s[0])
    n_steps = s.size - 1
    # Largest |c| on each step: at its ends or at an element boundary inside.
    at = np.abs(trajectory.curvature_1pm(s))
    step_c = np.maximum(at[:-1], at[1:])
    knots = trajectory.knots_m
    inside = (knots > 0) & (knots < layout.length_m)
    k_step = np.clip(np.floor(knots[inside] / ds).astype(np.int64), 0, n_steps - 1)
    np.maximum.at(step_c, k_step, np.abs(trajectory.curvature_1pm(knots[inside])))
    # Slowest class speed on each step: the class at its start and every
    # segment beginning inside it or at its end.
    v_class = np.asarray(rider.speed_mps, dtype=np.float64)
    step_v = v_class[layout.class_at(s[:-1])]
    starts = layout.boundaries_m[1:-1]
    b_step = np.clip(np.ceil(starts / ds - 1e-12).astype(np.int64) - 1, 0, n_steps - 1)
    np.minimum.at(step_v, b_step, v_class[layout.class_index[1:]])
    c = np.concatenate(([step_c[0]], np.maximum(step_c[:-1], step_c[1:]), [step_c[-1]]))
    v_r = np.concatenate(([step_v[0]], np.minimum(step_v[:-1], step_v[1:]), [step_v[-1]]))
    with np.errstate(divide="ignore"):
        v_c = np.sqrt(rider.lateral_mps2 / c)
    return SpeedLimits(s, c, v_c, v_r)


def _straight_run(u0: float, upper: np.ndarray, step: float) -> np.ndarray:
    """``u_k = min(upper_k, u_(k-1) + step)`` from ``u0``, as one cumulative minimum."""
    k = np.arange(upper.size + 1, dtype=np.float64)
    v = np.empty(upper.size + 1)
    v[0] = u0
    v[1:] = upper - step * k[1:]
    return (np.minimum.accumulate(v) + step * k)[1:]


def _curved_run(u0: float, upper: list[float], curv: list[float], h: float, r: float,
                cap: float) -> list[float]:
    """Forward steps that touch a curve (see :func:`_forward`)."""
    r2 = r * r
    h2 = h * h
    hcap = h * cap
    out = []
    x = u0
    sqrt = math.sqrt
    for k, ub in enumerate(upper):
        c0 = curv[k]
        c1 = curv[k + 1]
        best = x + hcap
        t = c0 * x
        g = r2 - t * t
        cand = x + h * sqrt(g) if g > 0.0 else x
        if cand < best:
            best = cand
        if c1 > 0.0:
            q = 1.0 + h2 * c1 * c1
            t = c1 * x
            d = r2 * q - t * t
            cand = (x + h * sqrt(d)) / q if d > 0.0 else x
            if cand < best:
                best = cand
        x = ub if ub < best else best
        out.append(x)
    return out


def _forward(upper_m2ps2: np.ndarray, curvature_1pm: np.ndarray, ds_m: float,
             friction_mps2: float, cap_mps2: float) -> np.ndarray:
    """Forward pass on ``u = v^2``: the highest ``u`` each step can reach.

    From ``u`` at a point of curvature ``c0`` to ``x`` at the next (``c1``),
    accelerating: ``x - u <= h sqrt(R^2 - (c0 u)^2)`` (circle at the start,
    ``h = 2 ds``), ``x - u <= h cap``, and ``x - u <= h sqrt(R^2 - (c1 x)^2)``
    (circle at the end), whose largest root is
    ``x = (u + h sqrt(R^2 (1 + h^2 c1^2) - c1^2 u^2)) / (1 + h^2 c1^2)``;
    then ``x <= upper``.
    """
    u = np.array(upper_m2ps2, dtype=np.float64)
    c = np.asarray(curvature_1pm, dtype=np.float64)
    h = 2.0 * ds_m
    straight_step = min(cap_mps2, friction_mps2) * h
    curved = (c[:-1] > 0) | (c[1:] > 0)
    change = np.flatnonzero(np.diff(curved.astype(np.int8))) + 1
    bounds = np.concatenate(([0], change, [curved.size]))
    for p, q in itertools.pairwise(bounds):
        if q <= p:
            continue
        if curved[p]:
            u[p + 1 : q + 1] = _curved_run(float(u[p]), u[p + 1 : q + 1].tolist(),
                                           c[p : q + 1].tolist(), h, friction_mps2, cap_mps2)
        else:
            u[p + 1 : q + 1] = _straight_run(float(u[p]), u[p + 1 : q + 1], straight_step)
    return u


def grip_limit_mps(curvature_1pm: np.ndarray, ds_m: float, friction_mps2: float) -> np.ndarray:
    """``sqrt(R / (c sqrt(1 + (2 ds c)^2)))`` in m/s: the speed whose steps stay monotone.

    See the module docstring ("Why a grip limit"); infinite where ``c = 0``.
    """
    c = np.abs(np.asarray(curvature_1pm, dtype=np.float64))
    h = 2.0 * ds_m
    with np.errstate(divide="ignore"):
        return np.sqrt(friction_mps2 / (c * np.sqrt(1.0 + (h * c) ** 2)))


def max_speed_profile(v_max_s_mps: np.ndarray, curvature_1pm: np.ndarray, ds_m: float,
                      friction_mps2: float, accel_mps2: float | None = None,
                      brake_mps2: float | None = None) -> np.ndarray:
    """The speed profile in m/s under ``v_max,s`` and the gg circle (forward-backward pass).

    Parameters
    ----------
    v_max_s_mps:
        Upper speed limit at each grid point in m/s (finite, > 0), shape (n,).
    curvature_1pm:
        Curvature magnitude at each grid point in 1/m, shape (n,); with
        ``v_max_s^2 c <= friction`` (the limits of :func:`speed_limits` ensure it).
    ds_m:
        Grid spacing in m.
    friction_mps2:
        Radius ``R`` of the gg circle in m/s^2.
    accel_mps2, brake_mps2:
        Optional caps of acceleration and deceleration in m/s^2.
    """
    v = np.asarray(v_max_s_mps, dtype=np.float64)
    c = np.abs(np.asarray(curvature_1pm, dtype=np.float64))
    if v.ndim != 1 or v.size < 2 or c.shape != v.shape:
        raise ConfigError("speed limits and curvature must be 1-D arrays of the same length >= 2")
    if not (np.all(np.isfinite(v)) and np.all(v > 0)):
        raise ConfigError("speed limits must be finite and positive (m/s)")
    if not (math.isfinite(friction_mps2) and friction_mps2 > 0):
        raise ConfigError(f"friction circle radius must be positive, got {friction_mps2!r}")
    acc = friction_mps2 if accel_mps2 is None else accel_mps2
    brk = friction_mps2 if brake_mps2 is None else brake_mps2
    upper = np.minimum(v, grip_limit_mps(c, ds_m, friction_mps2)) ** 2
    forward = _forward(upper, c, ds_m, friction_mps2, acc)
    both = _forward(forward[::-1], c[::-1], ds_m, friction_mps2, brk)[::-1]
    return np.sqrt(both)


def friction_use(speed_mps: np.ndarray, curvature_1pm: np.ndarray, ds_m: float,
                 friction_mps2: float) -> np.ndarray:
    """``sqrt(a^2 + a_lat^2) / R`` of each step, the larger of its two ends, shape (n - 1,)."""
    u = np.asarray(speed_mps, dtype=np.float64) ** 2
    c = np.abs(np.asarray(curvature_1pm, dtype=np.float64))
    a = np.diff(u) / (2.0 * ds_m)
    lat = u * c
    return np.hypot(a, np.maximum(lat[:-1], lat[1:])) / friction_mps2


@dataclass(frozen=True, eq=False)
class SpeedProfile:
    """A rider's speed along the distance grid of a track.

    ``speed_mps`` at ``limits.s_m``; ``accel_lon_mps2`` the constant
    acceleration of each step (n - 1); ``time_s`` when each point is reached.
    """

    rider: Rider
    limits: SpeedLimits
    speed_mps: np.ndarray

    @property
    def s_m(self) -> np.ndarray:
        """Grid distances in m."""
        return self.limits.s_m

    @property
    def accel_lon_mps2(self) -> np.ndarray:
        """Longitudinal acceleration of each step in m/s^2, shape (n - 1,)."""
        return np.diff(self.speed_mps**2) / (2.0 * self.limits.ds_m)

    @property
    def time_s(self) -> np.ndarray:
        """Time in s at each grid point, from 0."""
        dt = 2.0 * self.limits.ds_m / (self.speed_mps[:-1] + self.speed_mps[1:])
        return np.concatenate(([0.0], np.cumsum(dt)))

    @property
    def duration_s(self) -> float:
        """Time to ride the track in s."""
        return float(self.time_s[-1])

    def friction_use(self) -> np.ndarray:
        """Friction-circle use of each step (see :func:`friction_use`)."""
        return friction_use(self.speed_mps, self.limits.curvature_1pm, self.limits.ds_m,
                            self.rider.friction_mps2)


def speed_profile(layout: ClassLayout, trajectory: Trajectory, rider: Rider,
                  ds_m: float = DEFAULT_SPEED_DS_M) -> SpeedProfile:
    """The rider's speed profile on the track (limits, then :func:`max_speed_profile`)."""
    lim = speed_limits(layout, trajectory, rider, ds_m)
    v = max_speed_profile(lim.v_max_s_mps, lim.curvature_1pm, lim.ds_m, rider.friction_mps2,
                          rider.accel_mps2, rider.brake_mps2)
    return SpeedProfile(rider, lim, v)


@dataclass(frozen=True, eq=False)
class TimeSeries:
    """A speed profile sampled in time (the columns of the speed CSV).

    ``t_s`` s, ``s_m`` m, ``speed_mps``, ``accel_lon_mps2`` (the step's
    constant acceleration), ``accel_lat_mps2`` (``v^2 c``, signed like ``c``),
    ``curvature_1pm`` (signed, positive left), ``class_index`` 0..7.
    """

    t_s: np.ndarray
    s_m: np.ndarray
    speed_mps: np.ndarray
    accel_lon_mps2: np.ndarray
    accel_lat_mps2: np.ndarray
    curvature_1pm: np.ndarray
    class_index: np.ndarray


def resample(profile: SpeedProfile, trajectory: Trajectory, layout: ClassLayout,
             fs_hz: float = 10.0) -> TimeSeries:
    """Samples every ``1/fs_hz`` s from 0 to the end (constant acceleration within each step)."""
    if not (math.isfinite(fs_hz) and fs_hz > 0):
        raise ConfigError(f"sample rate must be positive (Hz), got {fs_hz!r}")
    t_grid = profile.time_s
    v = profile.speed_mps
    a = profile.accel_lon_mps2
    s_grid = profile.s_m
    count = math.floor(t_grid[-1] * fs_hz + 1e-9) + 1
    t = np.arange(count) / fs_hz
    i = np.clip(np.searchsorted(t_grid, t, side="right") - 1, 0, a.size - 1)
    tau = t - t_grid[i]
    speed = v[i] + a[i] * tau
    s = np.minimum(s_grid[i] + v[i] * tau + 0.5 * a[i] * tau * tau, s_grid[i + 1])
    c = trajectory.curvature_1pm(s)
    return TimeSeries(t, s, speed, a[i], speed * speed * c, c, layout.class_at(s))

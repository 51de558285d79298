"""Readable specification of the load-model step loop (pure Python, slow).

The compiled twin ``_halfcar.c`` must give the same numbers (the tests
check it to 1e-12 relative). Both integrate the nonlinear half-vehicle of
:mod:`replay.loads.model` with classic fourth-order Runge-Kutta at a fixed
step ``h``; inputs are given at half steps (index ``2k`` at ``t = k h``,
``2k+1`` at ``t = (k + 1/2) h``).

Gravity acts in the model's plane as ``g n`` with the load factor ``n`` per
half step (``n = 1`` on a straight; ``1 / cos(phi_i)`` in a quasi-steady
curve, where the model's plane is the plane of the resultant of gravity and
the centripetal acceleration: :mod:`replay.loads.cornering`). ``n = 1``
gives bit for bit the straight-line model.

Parameter vector ``p`` (see :func:`replay.loads.model.pack_parameters`)::

    0 m_s   1 J_s   2 m_f   3 m_r   4 a   5 b   6 k_f   7 k_r
    8 k_tf  9 k_tr  10 d_t  11 g    12 h_cog  13 c_f0  14 c_r0
    15 t_f0 16 t_r0

State ``x = (z_s, theta, z_f, z_r, dz_s, dtheta, dz_f, dz_r)`` around the
static equilibrium on a flat road (all zero at rest).
Outputs per step, row ``k`` at ``t = k h``::

    0 F_z front tyre   1 F_z rear tyre   2 F_susp front   3 F_susp rear
    4 compression front (incl. static)   5 compression rear (incl. static)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = ["damper_force", "derivatives", "run"]


def damper_force(v: float, vel: Sequence[float], force: Sequence[float]) -> float:
    """Piecewise-linear force over velocity, extended linearly past both ends."""
    n = len(vel)
    if v <= vel[0]:
        j = 0
    elif v >= vel[n - 1]:
        j = n - 2
    else:
        lo, hi = 0, n - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if vel[mid] <= v:
                lo = mid
            else:
                hi = mid
        j = lo
    slope = (force[j + 1] - force[j]) / (vel[j + 1] - vel[j])
    return force[j] + slope * (v - vel[j])


def _forces(x: Sequence[float], p: Sequence[float], u: Sequence[float],
            damp: Sequence[Sequence[float]]) -> tuple[float, float, float, float, float, float]:
    a, b = p[4], p[5]
    cf = x[2] - x[0] - a * x[1]
    cr = x[3] - x[0] + b * x[1]
    dcf = x[6] - x[4] - a * x[5]
    dcr = x[7] - x[4] + b * x[5]
    fsf = p[6] * (cf + p[13]) + damper_force(dcf, damp[0], damp[1])
    fsr = p[7] * (cr + p[14]) + damper_force(dcr, damp[2], damp[3])
    # Tyres push, never pull: no force once the wheel leaves the road.
    def_f = u[0] - x[2] + p[15]
    def_r = u[2] - x[3] + p[16]
    ftf = p[8] * def_f + p[10] * (u[1] - x[6]) if def_f > 0 else 0.0
    ftr = p[9] * def_r + p[10] * (u[3] - x[7]) if def_r > 0 else 0.0
    return max(ftf, 0.0), max(ftr, 0.0), fsf, fsr, cf + p[13], cr + p[14]


def derivatives(x: Sequence[float], p: Sequence[float], u: Sequence[float], ax: float,
                nz: float, damp: Sequence[Sequence[float]]) -> list[float]:
    """dx/dt of the half-vehicle with gravity (times the load factor ``nz``), lift-off and
    load transfer."""
    ftf, ftr, fsf, fsr, _, _ = _forces(x, p, u, damp)
    ms, js, mf, mr, a, b, g, hcog = p[0], p[1], p[2], p[3], p[4], p[5], p[11] * nz, p[12]
    # Static preloads cancel gravity at rest, so gravity appears through them.
    return [
        x[4], x[5], x[6], x[7],
        (fsf + fsr) / ms - g,
        (a * fsf - b * fsr + ms * ax * hcog) / js,
        (ftf - fsf) / mf - g,
        (ftr - fsr) / mr - g,
    ]


def run(p: Sequence[float], u: Sequence[Sequence[float]], ax: Sequence[float],
        nz: Sequence[float], damp: Sequence[Sequence[float]], state: list[float], h: float,
        out: list[list[float]]) -> None:
    """Integrate ``len(out) - 1`` steps from ``state`` (updated in place).

    ``u[i]`` = (z_front, dz_front, z_rear, dz_rear) at half step ``i``;
    ``ax[i]`` the longitudinal acceleration there and ``nz[i]`` the load
    factor; ``out[k]`` gets the six outputs at step ``k``.
    """
    x = list(state)
    n = len(out) - 1
    for k in range(n + 1):
        ftf, ftr, fsf, fsr, cf, cr = _forces(x, p, u[2 * k], damp)
        out[k][:] = [ftf, ftr, fsf, fsr, cf, cr]
        if k == n:
            break
        k1 = derivatives(x, p, u[2 * k], ax[2 * k], nz[2 * k], damp)
        x2 = [xi + 0.5 * h * di for xi, di in zip(x, k1, strict=True)]
        k2 = derivatives(x2, p, u[2 * k + 1], ax[2 * k + 1], nz[2 * k + 1], damp)
        x3 = [xi + 0.5 * h * di for xi, di in zip(x, k2, strict=True)]
        k3 = derivatives(x3, p, u[2 * k + 1], ax[2 * k + 1], nz[2 * k + 1], damp)
        x4 = [xi + h * di for xi, di in zip(x, k3, strict=True)]
        k4 = derivatives(x4, p, u[2 * k + 2], ax[2 * k + 2], nz[2 * k + 2], damp)
        x = [xi + h / 6.0 * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
             for xi, d1, d2, d3, d4 in zip(x, k1, k2, k3, k4, strict=True)]
        if not all(math.isfinite(v) for v in x):
            raise FloatingPointError(f"the simulation diverged at step {k}")
    state[:] = x

"""Tyre enveloping: the effective road a tyre feels, by the tandem-cam model.

A tyre does not feel the road at a point. Over an obstacle shorter than its
contact patch, or a sharp step, it wraps around the shape and feels a
smoothed, longer profile; on a smooth wave it follows the road. The
tandem-cam model of Schmeitz and Pacejka captures this with geometry only:
two rigid cams whose contour is the tyre's own (an ellipse
``(x / a_e)^c_e + (z / b_e)^c_e = 1``) rest on the road a base length
``l_s`` apart, one at each end of the contact patch; each cam sits as low as
the road lets it (it may touch the road but not cut into it), and the
effective road height under the wheel is the mean of the two cam bottoms::

    h(X) = max_{|x| <= a_e} [ z(X + x) + b_e (1 - |x / a_e|^c_e)^(1/c_e) ] - b_e
    w(X) = (h(X - l_s / 2) + h(X + l_s / 2)) / 2

On a flat or gently curved road ``w = z``; into a dip shorter than the cam
the cam bridges it; up a kerb the height rises over the chord the tyre
contour needs, not in a step. The vertical tyre force then acts on the
effective road (``k_T (w - z_wheel) + d_T (dw/dt - dz_wheel/dt)``), as in
MF-Swift. (The tandem's effective slope ``(h_f - h_r) / l_s`` turns the
force and adds a longitudinal component; an in-plane vertical model has no
use for it.)

Parameters, from the vehicle file's ``[tyre.front]`` / ``[tyre.rear]``
tables: ``unloaded_radius_m`` (``r_0``), and optionally ``cam_length_ratio``
(``a_e / r_0``, default 1), ``cam_height_ratio`` (``b_e / r_0``, default 1),
``cam_order`` (``c_e``, default 2) and ``contact_length_m`` (``2a``, default
the load model's ``contact_length_m``), with ``l_s = base_ratio * 2a``
(``base_ratio`` 0.8). With the defaults the cam is the tyre's unloaded
circle, which is what a motorcycle tyre's round tread contour is along the
road; 0.8 is MF-Swift's default ``ELLIPS_SHIFT`` (and ``a_e = b_e = r_0``
its default ``ELLIPS_LENGTH = ELLIPS_HEIGHT = 1``; car tyres take an order
``ELLIPS_ORDER`` of about 1.8, flatter shoulders than a motorcycle's).

Sources: A. J. C. Schmeitz, *A Semi-Empirical Three-Dimensional Model of the
Pneumatic Tyre Rolling over Arbitrarily Uneven Road Surfaces*, PhD thesis,
TU Delft 2004, ch. 4 (the tandem of elliptical cams and the effective road
plane); A. J. C. Schmeitz and H. B. Pacejka, "A semi-empirical
three-dimensional tyre model for rolling over arbitrary road surfaces",
Vehicle System Dynamics 41 (suppl.) 2004, 341-350; H. B. Pacejka, *Tyre and
Vehicle Dynamics*, 3rd ed., Butterworth-Heinemann 2012, section 10.2.

The cams are evaluated on a grid of at most :data:`MAX_GRID_M` (the road is
interpolated linearly onto it where it is coarser), so the contour is
resolved to well under a millimetre.

Imports numpy and :mod:`replay.errors`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from replay.errors import TyreError

__all__ = [
    "BASE_RATIO",
    "MAX_GRID_M",
    "TandemCam",
    "TyreError",
    "effective_road_m",
    "tandem_cam_from_table",
]

#: Tandem base length over contact length (MF-Swift ``ELLIPS_SHIFT`` default).
BASE_RATIO = 0.8
#: Finest grid the cams need; coarser roads are interpolated onto it.
MAX_GRID_M = 0.01



@dataclass(frozen=True)
class TandemCam:
    """One tyre's enveloping geometry (see the module docstring), lengths in m."""

    unloaded_radius_m: float
    contact_length_m: float = 0.1
    cam_length_ratio: float = 1.0
    cam_height_ratio: float = 1.0
    cam_order: float = 2.0
    base_ratio: float = BASE_RATIO

    def __post_init__(self) -> None:
        for name in ("unloaded_radius_m", "contact_length_m", "cam_length_ratio",
                     "cam_height_ratio", "cam_order", "base_ratio"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not (
                    math.isfinite(value)):
                raise TyreError(f"tyre {name} must be a finite number, got {value!r}")
            object.__setattr__(self, name, float(value))
        if not 0.05 <= self.unloaded_radius_m <= 1.0:
            raise TyreError("tyre unloaded_radius_m must be between 0.05 and 1 m")
        if not 0.0 <= self.contact_length_m <= 0.5:
            raise TyreError("tyre contact_length_m must be between 0 and 0.5 m")
        if not (0.2 <= self.cam_length_ratio <= 2.0 and 0.2 <= self.cam_height_ratio <= 2.0):
            raise TyreError("tyre cam_length_ratio and cam_height_ratio must be 0.2 to 2")
        if not 1.0 <= self.cam_order <= 4.0:
            raise TyreError("tyre cam_order must be between 1 and 4")
        if not 0.0 <= self.base_ratio <= 1.0:
            raise TyreError("tyre base_ratio must be between 0 and 1")

    @property
    def half_length_m(self) -> float:
        """``a_e``, half the cam's length."""
        return self.cam_length_ratio * self.unloaded_radius_m

    @property
    def height_m(self) -> float:
        """``b_e``, the cam's half height."""
        return self.cam_height_ratio * self.unloaded_radius_m

    @property
    def base_length_m(self) -> float:
        """``l_s``, the distance between the two cams."""
        return self.base_ratio * self.contact_length_m

    def key(self) -> list[float]:
        """The parameters, for cache keys."""
        return [self.unloaded_radius_m, self.contact_length_m, self.cam_length_ratio,
                self.cam_height_ratio, self.cam_order, self.base_ratio]


def tandem_cam_from_table(table: Any, source: str, contact_length_m: float) -> TandemCam:
    """A :class:`TandemCam` from a ``[tyre.front]`` / ``[tyre.rear]`` table."""
    if not isinstance(table, Mapping):
        raise TyreError(f"{source}: must be a table with unloaded_radius_m")
    known = {"unloaded_radius_m", "contact_length_m", "cam_length_ratio", "cam_height_ratio",
             "cam_order"}
    unknown = sorted(set(table) - known)
    if unknown:
        raise TyreError(f"{source}: unknown key(s) {unknown}; known are {sorted(known)}")
    if "unloaded_radius_m" not in table:
        raise TyreError(f"{source}: missing unloaded_radius_m (the free tyre radius, m)")
    try:
        return TandemCam(**{"contact_length_m": contact_length_m, **table})
    except TyreError as exc:
        raise TyreError(f"{source}: {exc}") from None


def _cam_bottom_m(z: np.ndarray, ds_m: float, cam: TandemCam) -> np.ndarray:
    """``h``: height of one cam's lowest point resting on the road at each grid point."""
    n = math.floor(cam.half_length_m / ds_m)
    x = np.arange(-n, n + 1) * ds_m
    u = np.minimum(np.abs(x) / cam.half_length_m, 1.0)
    contour = cam.height_m * (1.0 - u**cam.cam_order) ** (1.0 / cam.cam_order)
    padded = np.pad(z, n, mode="edge")
    h = np.full(z.size, -np.inf)
    for j in range(2 * n + 1):
        np.maximum(h, padded[j : j + z.size] + contour[j], out=h)
    return h - cam.height_m


def effective_road_m(s_m: np.ndarray, z_m: np.ndarray,
                     cam: TandemCam | None) -> tuple[np.ndarray, np.ndarray]:
    """The effective road ``(s, w)`` a tyre feels on the road ``(s, z)`` (m).

    ``s_m`` increasing, ``z`` linear in between. The result is on a grid of at
    most :data:`MAX_GRID_M` spacing over the same span (the road's own grid
    where that is fine enough and uniform); beyond the road's ends it
    continues level. ``cam=None`` is a point contact: the road itself.
    """
    s = np.asarray(s_m, dtype=np.float64)
    z = np.asarray(z_m, dtype=np.float64)
    if cam is None:
        return s, z
    steps = np.diff(s)
    uniform = steps.size > 0 and np.ptp(steps) <= 1e-9 * max(1.0, float(steps.max()))
    if uniform and steps[0] <= MAX_GRID_M * (1 + 1e-9):
        grid, zz = s, z
    else:
        count = math.ceil((s[-1] - s[0]) / MAX_GRID_M) + 1
        grid = np.linspace(s[0], s[-1], count)
        zz = np.interp(grid, s, z)
    ds = float(grid[1] - grid[0]) if grid.size > 1 else MAX_GRID_M
    h = _cam_bottom_m(zz, ds, cam)
    k = round(0.5 * cam.base_length_m / ds)
    if k == 0:
        return grid, h
    padded = np.pad(h, k, mode="edge")
    return grid, 0.5 * (padded[: h.size] + padded[2 * k :])

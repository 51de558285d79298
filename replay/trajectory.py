"""Trajectory of a virtual track: straights and symmetric trapezoid curves (thesis Eq. 4.9-4.11).

Each classified curve (length ``s_tot``, mean curvature ``c_mean``, maximum
``c_max``, direction) becomes a clothoid in, an arc and a clothoid out:
``s_1 = s_tot (1 - c_mean / c_max)``, ``s_2 = s_tot - 2 s_1``, ``s_3 = s_1``.
Its mean curvature, and so its heading change ``c_mean s_tot``, is kept.
Between curves the track is straight. Curvature in this package is signed,
positive to the left (counter-clockwise, as in OpenDRIVE and OpenCRG); the
onboard curve list stores magnitudes with ``direction`` "left"/"right".

Bad curves are repaired or dropped, and every repair is reported as a
:class:`CurveIssue` (:func:`plan_curves`), in this order:

1. ``invalid`` (non-finite or non-positive numbers, unknown direction) and
   ``zero_length``: dropped.
2. ``beyond_end``: cut at the track's ends (dropped if nothing is left).
3. ``contained`` (inside the previous curve): dropped; ``overlap`` (starts
   before the previous one ends): both are cut at the middle of the overlap.
4. ``too_short`` (shorter than ``min_length_m``, default 2 m, which no real
   curve of the onboard detector is: it needs 2 s at 2.5 m/s): dropped.
5. ``mean_above_max``: an arc of the mean curvature (``c_max = c_mean``).
6. ``too_sharp`` (``c_max`` above ``max_curvature_1pm``): both curvatures
   limited to it.
7. ``mean_below_half_max``: no symmetric trapezoid has a mean below half
   its maximum; the curve becomes a triangle with the same ``c_max`` and
   heading change, ``2 s_tot c_mean / c_max`` long, centred on the original.
   The maximum is kept because it matters most for the loads (thesis,
   citing [39]).

Heading is integrated exactly (quadratic in each element); positions are
integrated with 8-point Gauss-Legendre quadrature on pieces turning by at
most 0.2 rad, which is exact to rounding.

:func:`gps_deviation` compares the rebuilt trajectory with GPS positions
(thesis Fig. 4.11) after the best rigid fit, as the rebuilt track has no
absolute position or heading.

Imports numpy, :mod:`onboard.curves` (the curve record), :mod:`replay.errors` and
:mod:`onboard.simulation.road` (a search helper).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from onboard.curves import Curve
from onboard.simulation.road import sorted_searchsorted
from replay.errors import TrackInputError

__all__ = [
    "DEFAULT_MAX_CURVATURE_1PM",
    "DEFAULT_MIN_CURVE_M",
    "CurveIssue",
    "Element",
    "GpsDeviation",
    "Trajectory",
    "TrapezoidCurve",
    "gps_deviation",
    "local_east_north_m",
    "plan_curves",
]

#: Shortest curve kept, m.
DEFAULT_MIN_CURVE_M = 2.0
#: Sharpest curvature kept, 1/m (radius 2 m: tighter than a motorcycle turns).
DEFAULT_MAX_CURVATURE_1PM = 0.5

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_PIECE_TURN_RAD = 0.2


@dataclass(frozen=True)
class TrapezoidCurve:
    """A curve as rebuilt: ``clothoid_m`` in, ``arc_m`` at ``curvature_1pm``, ``clothoid_m`` out.

    ``curvature_1pm`` is the signed maximum (positive left); ``start_m`` the
    distance from the track's start in m.
    """

    start_m: float
    clothoid_m: float
    arc_m: float
    curvature_1pm: float

    @property
    def length_m(self) -> float:
        """``s_tot`` in m."""
        return 2.0 * self.clothoid_m + self.arc_m

    @property
    def end_m(self) -> float:
        """Where the curve ends, m from the track's start."""
        return self.start_m + self.length_m

    @property
    def heading_change_rad(self) -> float:
        """Signed heading change ``c_max (s_1 + s_2)`` in rad."""
        return self.curvature_1pm * (self.clothoid_m + self.arc_m)


@dataclass(frozen=True)
class CurveIssue:
    """A curve of the input that was repaired or dropped.

    ``index``: position in the input list; ``problem``: one of the names in
    the module docstring; ``action``: what was done, in words.
    """

    index: int
    start_distance_m: float
    problem: str
    action: str


@dataclass
class _Work:
    index: int
    start: float
    length: float
    mean: float
    peak: float
    sign: float


def _validate(curves: Sequence[Curve], issues: list[CurveIssue], length_m: float) -> list[_Work]:
    out = []
    for i, c in enumerate(curves):
        numbers = (c.start_distance_m, c.length_m, c.mean_curvature_1pm, c.max_curvature_1pm)
        if not all(isinstance(x, int | float) and math.isfinite(x) for x in numbers) or (
                c.direction not in ("left", "right")):
            issues.append(CurveIssue(i, float(c.start_distance_m), "invalid",
                                     "dropped: non-finite numbers or a direction other than "
                                     "left/right"))
            continue
        if c.length_m <= 0:
            issues.append(CurveIssue(i, c.start_distance_m, "zero_length", "dropped"))
            continue
        if c.mean_curvature_1pm <= 0 or c.max_curvature_1pm <= 0:
            issues.append(CurveIssue(i, c.start_distance_m, "invalid",
                                     "dropped: curvatures must be positive magnitudes"))
            continue
        start, end = c.start_distance_m, c.start_distance_m + c.length_m
        if start < 0 or end > length_m:
            start, end = max(start, 0.0), min(end, length_m)
            if end <= start:
                issues.append(CurveIssue(i, c.start_distance_m, "beyond_end",
                                         f"dropped: outside the track (0..{length_m:.1f} m)"))
                continue
            issues.append(CurveIssue(i, c.start_distance_m, "beyond_end",
                                     f"cut to {start:.2f}..{end:.2f} m"))
        out.append(_Work(i, start, end - start, c.mean_curvature_1pm, c.max_curvature_1pm,
                         1.0 if c.direction == "left" else -1.0))
    return out


def _resolve_overlaps(work: list[_Work], issues: list[CurveIssue]) -> list[_Work]:
    kept: list[_Work] = []
    for w in sorted(work, key=lambda w: (w.start, w.index)):
        if kept:
            prev = kept[-1]
            prev_end = prev.start + prev.length
            if w.start + w.length <= prev_end + 1e-9:
                issues.append(CurveIssue(w.index, w.start, "contained",
                                         f"dropped: lies inside curve {prev.index}"))
                continue
            if w.start < prev_end - 1e-9:
                mid = 0.5 * (w.start + prev_end)
                issues.append(CurveIssue(w.index, w.start, "overlap",
                                         f"overlaps curve {prev.index} by {prev_end - w.start:.2f} "
                                         f"m: both cut at {mid:.2f} m"))
                prev.length = mid - prev.start
                w.length = w.start + w.length - mid
                w.start = mid
        kept.append(w)
    return kept


def plan_curves(curves: Sequence[Curve], length_m: float, *,
                min_length_m: float = DEFAULT_MIN_CURVE_M,
                max_curvature_1pm: float = DEFAULT_MAX_CURVATURE_1PM,
                ) -> tuple[tuple[TrapezoidCurve, ...], tuple[CurveIssue, ...]]:
    """Trapezoids (Eq. 4.9-4.11) for classified curves on a track of ``length_m`` m.

    Returns the curves in order along the track, none overlapping, and the
    issues found (see the module docstring for the rules).
    """
    if not (math.isfinite(length_m) and length_m > 0):
        raise TrackInputError(f"track length must be positive, got {length_m!r} m")
    if not (math.isfinite(max_curvature_1pm) and max_curvature_1pm > 0):
        raise TrackInputError(f"max_curvature_1pm must be positive, got {max_curvature_1pm!r}")
    issues: list[CurveIssue] = []
    work = _resolve_overlaps(_validate(curves, issues, length_m), issues)
    out = []
    for w in work:
        if w.length < min_length_m:
            issues.append(CurveIssue(w.index, w.start, "too_short",
                                     f"dropped: {w.length:.2f} m is shorter than "
                                     f"{min_length_m:g} m"))
            continue
        mean, peak, start, length = w.mean, w.peak, w.start, w.length
        if mean > peak * (1 + 1e-9):
            issues.append(CurveIssue(w.index, start, "mean_above_max",
                                     f"mean {mean:.4g} above max {peak:.4g} 1/m: an arc of the "
                                     "mean curvature"))
            peak = mean
        if peak > max_curvature_1pm:
            issues.append(CurveIssue(w.index, start, "too_sharp",
                                     f"curvature {peak:.4g} 1/m limited to "
                                     f"{max_curvature_1pm:g} 1/m"))
            peak, mean = max_curvature_1pm, min(mean, max_curvature_1pm)
        mean = min(mean, peak)
        if mean < 0.5 * peak:
            new_length = 2.0 * length * mean / peak
            issues.append(CurveIssue(w.index, start, "mean_below_half_max",
                                     f"mean {mean:.4g} below half the max {peak:.4g} 1/m: a "
                                     f"triangle {new_length:.2f} m long with the same max and "
                                     "heading change"))
            start += 0.5 * (length - new_length)
            length, mean = new_length, 0.5 * peak
        s1 = length * (1.0 - mean / peak)
        s2 = max(length - 2.0 * s1, 0.0)
        out.append(TrapezoidCurve(start, s1, s2, w.sign * peak))
    return tuple(out), tuple(sorted(issues, key=lambda x: x.index))


@dataclass(frozen=True)
class Element:
    """One OpenDRIVE plan-view geometry: ``kind`` "line", "spiral" or "arc".

    ``s_m`` start along the track, ``length_m``, signed curvatures at the start
    and end in 1/m (equal for lines and arcs), start pose ``x_m``, ``y_m``,
    ``hdg_rad``.
    """

    kind: str
    s_m: float
    length_m: float
    curv_start_1pm: float
    curv_end_1pm: float
    x_m: float
    y_m: float
    hdg_rad: float


def _raw_elements(length_m: float, curves: Sequence[TrapezoidCurve]
                  ) -> list[tuple[str, float, float, float, float]]:
    out: list[tuple[str, float, float, float, float]] = []
    pos = 0.0
    for c in curves:
        if c.start_m > pos:
            out.append(("line", pos, c.start_m - pos, 0.0, 0.0))
        k = c.curvature_1pm
        pieces = (("spiral", c.clothoid_m, 0.0, k), ("arc", c.arc_m, k, k),
                  ("spiral", c.clothoid_m, k, 0.0))
        s = c.start_m
        for kind, ln, k0, k1 in pieces:
            if ln > 0:
                out.append((kind, s, ln, k0, k1))
                s += ln
        pos = c.end_m
    if length_m > pos:
        out.append(("line", pos, length_m - pos, 0.0, 0.0))
    return out


class Trajectory:
    """Curvature, heading and position along a track of straights and trapezoid curves.

    Build with :meth:`from_curves`. Distances ``s`` in m from the start;
    the start pose is ``(0, 0)`` heading 0 unless given.
    """

    def __init__(self, length_m: float, curves: Sequence[TrapezoidCurve] = (), *,
                 x0_m: float = 0.0, y0_m: float = 0.0, hdg0_rad: float = 0.0) -> None:
        self.length_m = float(length_m)
        self.curves = tuple(curves)
        raw = _raw_elements(self.length_m, self.curves)
        kinds = [r[0] for r in raw]
        s = np.array([r[1] for r in raw])
        ln = np.array([r[2] for r in raw])
        k0 = np.array([r[3] for r in raw])
        k1 = np.array([r[4] for r in raw])
        hdg = hdg0_rad + np.concatenate(([0.0], np.cumsum(0.5 * (k0 + k1) * ln)[:-1]))
        self._s, self._len, self._k0, self._k1, self._hdg = s, ln, k0, k1, hdg
        # Pieces for the position quadrature: each turns by at most 0.2 rad.
        turn = np.maximum(np.abs(k0), np.abs(k1)) * ln
        count = np.maximum(1, np.ceil(turn / _PIECE_TURN_RAD)).astype(np.int64)
        owner = np.repeat(np.arange(len(raw)), count)
        first = np.concatenate(([0], np.cumsum(count)[:-1]))
        part = np.arange(owner.size) - first[owner]
        plen = ln[owner] / count[owner]
        self._p_owner = owner
        self._p_s = s[owner] + part * plen
        self._p_len = plen
        dx, dy = self._local_integral(owner, self._p_s, plen)
        self._p_x = x0_m + np.concatenate(([0.0], np.cumsum(dx)[:-1]))
        self._p_y = y0_m + np.concatenate(([0.0], np.cumsum(dy)[:-1]))
        start = first
        self.elements = tuple(
            Element(kinds[e], float(s[e]), float(ln[e]), float(k0[e]), float(k1[e]),
                    float(self._p_x[start[e]]), float(self._p_y[start[e]]), float(hdg[e]))
            for e in range(len(raw)))
        self.end_x_m = float(self._p_x[-1] + dx[-1])
        self.end_y_m = float(self._p_y[-1] + dy[-1])

    @classmethod
    def from_curves(cls, length_m: float, curves: Sequence[Curve], **plan: float
                    ) -> tuple[Trajectory, tuple[CurveIssue, ...]]:
        """Plan the curves (:func:`plan_curves`) and build the trajectory."""
        planned, issues = plan_curves(curves, length_m, **plan)
        return cls(length_m, planned), issues

    @property
    def knots_m(self) -> np.ndarray:
        """Element boundaries in m (where the curvature's slope changes), with 0 and the end."""
        return np.concatenate((self._s, [self.length_m]))

    def _element(self, s: np.ndarray) -> np.ndarray:
        if s.ndim == 1 and s.size > 1000 and np.all(np.diff(s) >= 0):
            k = sorted_searchsorted(self._s, s, side="right")
        else:
            k = np.searchsorted(self._s, s, side="right")
        return np.clip(k - 1, 0, self._s.size - 1)

    def curvature_1pm(self, s_m: np.ndarray) -> np.ndarray:
        """Signed curvature in 1/m (positive left) at distances ``s_m``."""
        s = np.asarray(s_m, dtype=np.float64)
        e = self._element(s)
        t = np.clip(s - self._s[e], 0.0, self._len[e])
        return self._k0[e] + (self._k1[e] - self._k0[e]) * t / self._len[e]

    def _heading_in(self, e: np.ndarray, t: np.ndarray) -> np.ndarray:
        slope = (self._k1[e] - self._k0[e]) / self._len[e]
        return self._hdg[e] + self._k0[e] * t + 0.5 * slope * t * t

    def heading_rad(self, s_m: np.ndarray) -> np.ndarray:
        """Heading in rad (counter-clockwise from x, not wrapped) at distances ``s_m``."""
        s = np.asarray(s_m, dtype=np.float64)
        e = self._element(s)
        return self._heading_in(e, s - self._s[e])

    def heading_on_grid_rad(self, start_m: float, ds_m: float, count: int) -> np.ndarray:
        """:meth:`heading_rad` at ``start_m + k ds_m``, k = 0..count-1, element by element.

        The same values as :meth:`heading_rad` (to rounding), without a search
        or gather per point: several times faster for millions of points.
        """
        out = np.empty(max(int(count), 0))
        if out.size == 0:
            return out
        k = np.arange(out.size, dtype=np.float64)
        s_end = start_m + (out.size - 1) * ds_m
        first = int(self._element(np.array([start_m]))[0])
        last = int(self._element(np.array([s_end]))[0])
        for e in range(first, last + 1):
            # Points of element e: s in [s_e, s_(e+1)), the first and last element open-ended.
            lo = 0 if e == first else int(np.ceil((self._s[e] - start_m) / ds_m - 1e-9))
            hi = out.size if e == last else int(np.ceil((self._s[e + 1] - start_m) / ds_m - 1e-9))
            lo, hi = max(lo, 0), min(hi, out.size)
            if hi <= lo:
                continue
            t = start_m + k[lo:hi] * ds_m - self._s[e]
            slope = (self._k1[e] - self._k0[e]) / self._len[e]
            out[lo:hi] = self._hdg[e] + t * (self._k0[e] + 0.5 * slope * t)
        return out

    def _local_integral(self, e: np.ndarray, s0: np.ndarray, t: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray]:
        """Displacement from ``s0`` to ``s0 + t`` inside element ``e`` (Gauss-Legendre)."""
        nodes = s0[:, None] + 0.5 * t[:, None] * (1.0 + _GL_X[None, :])
        phi = self._heading_in(e[:, None], nodes - self._s[e][:, None])
        half = 0.5 * t
        return half * (np.cos(phi) @ _GL_W), half * (np.sin(phi) @ _GL_W)

    def position_m(self, s_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(x_m, y_m)`` of the trajectory at distances ``s_m`` (clamped to the track)."""
        s = np.clip(np.asarray(s_m, dtype=np.float64), 0.0, self.length_m)
        shape = s.shape
        s = s.ravel()
        p = np.clip(np.searchsorted(self._p_s, s, side="right") - 1, 0, self._p_s.size - 1)
        dx, dy = self._local_integral(self._p_owner[p], self._p_s[p], s - self._p_s[p])
        return (self._p_x[p] + dx).reshape(shape), (self._p_y[p] + dy).reshape(shape)


@dataclass(frozen=True)
class GpsDeviation:
    """Distance between the rebuilt trajectory and GPS positions after a rigid fit.

    ``rms_m``, ``max_m``: deviations in m; ``rotation_rad`` and
    ``offset_m`` (east, north) the fit; ``points`` how many were compared.
    """

    rms_m: float
    max_m: float
    rotation_rad: float
    offset_m: tuple[float, float]
    points: int


def local_east_north_m(lat_deg: np.ndarray, lon_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """East and north in m from the first position (local tangent plane, WGS 84 radii)."""
    lat = np.radians(np.asarray(lat_deg, dtype=np.float64))
    lon = np.radians(np.asarray(lon_deg, dtype=np.float64))
    a, e2 = 6378137.0, 6.69437999014e-3
    s = math.sin(float(lat[0]))
    m = a * (1 - e2) / (1 - e2 * s * s) ** 1.5  # meridian radius
    n = a / math.sqrt(1 - e2 * s * s)  # prime vertical radius
    return (lon - lon[0]) * n * math.cos(float(lat[0])), (lat - lat[0]) * m


def gps_deviation(trajectory: Trajectory, s_m: np.ndarray, east_m: np.ndarray,
                  north_m: np.ndarray) -> GpsDeviation:
    """Thesis Fig. 4.11: how far the rebuilt trajectory lies from GPS positions.

    ``s_m`` is the distance travelled at each GPS fix (same odometer as the
    track); the rebuilt positions there are rotated and shifted onto the GPS
    positions by least squares (2-D Kabsch), then compared point by point.
    """
    s = np.asarray(s_m, dtype=np.float64)
    e = np.asarray(east_m, dtype=np.float64)
    n = np.asarray(north_m, dtype=np.float64)
    ok = np.isfinite(s) & np.isfinite(e) & np.isfinite(n)
    if ok.sum() < 2:
        raise TrackInputError("GPS comparison needs at least 2 finite positions")
    x, y = trajectory.position_m(s[ok])
    p = np.column_stack((x, y))
    q = np.column_stack((e[ok], n[ok]))
    pc, qc = p.mean(axis=0), q.mean(axis=0)
    h = (p - pc).T @ (q - qc)
    angle = math.atan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1])
    rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    fitted = (p - pc) @ rot.T + qc
    d = np.hypot(*(fitted - q).T)
    offset = qc - pc @ rot.T
    return GpsDeviation(float(np.sqrt(np.mean(d**2))), float(d.max()), angle,
                        (float(offset[0]), float(offset[1])), int(ok.sum()))

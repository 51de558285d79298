"""Rider profiles from classified logs: gg-diagram limits and top speed per road class.

The thesis (Section 4.4) suggests replacing the synthetic riders of Table 4.5
by thresholds from customer data. This module derives them from the
per-second records of classified logs and writes the rider TOML of
``replay track --rider`` (format: :mod:`replay.riders`; onboard writes the
text itself, it does not import replay). ``q`` is ``quantile``:

- ``lateral_g`` (``g_th``, Eq. 4.12): ``q`` of ``a_lat = v^2 c`` over the
  curve seconds (``v`` mean speed, ``c`` mean curvature inside curves).
- ``friction_g`` (gg circle, Eq. 4.13): ``q`` of ``sqrt(a_lon^2 + a_lat^2)``
  over the gg points, at least ``lateral_g`` and at most ``mu = 1``.
- ``accel_g``/``brake_g``: ``q`` of ``a_lon`` (``-a_lon``) over the
  accelerating (braking) points; written only if more than ``cap_margin``
  below the circle, which otherwise bounds it alone.
- ``speed_mps``: ``speed_quantile`` of the mean speed of the straight seconds
  (no curvature) of each class with at least ``min_seconds`` of them. Other
  classes are left out (replay gives them the speed of the next smoother
  class given); without A data, A takes the highest class speed (a warning).

A gg point sits on each boundary between two moving seconds one second
apart: ``a_lon`` the difference of their mean speeds over 1 s, ``a_lat`` the
smaller of their lateral accelerations (0 outside curves, so no point pairs
a curve's ``a_lat`` with the braking before it). Quantiles run
over the points beyond ``floor_g`` in their direction, so cruising does not
dilute them. 0.99 reads the limit a rider reaches again and again, and one
stray second in a hundred (a lean spike, a kerb) cannot move it; 0.95 for
speeds allows for traffic and for seconds misclassified into a rougher class.

What 1-s means do: ``v_(k+1) - v_k = integral a(t) w(t - (k+1)) dt`` with
the triangle ``w(x) = max(0, 1 - |x|)``, a 2-s moving average (a central
difference over three means would average over 3 s). A constant ``A``
lasting ``T`` shows fully only where a whole triangle fits in it (``T >= 2``
s at best, 3 s at worst alignment); 1 s reads 50-75 % of ``A``, 1.5 s
72-94 %. Replay's planner brakes and accelerates at the circle in such short
bursts, so each run of same-signed differences on a straight (no curve
second in it), at most :data:`MAX_FIT_BOUNDARIES` long and with a known
boundary on both sides, is fitted with one constant acceleration on
``[t0, t1]`` (``t1 - t0 >= MIN_PHASE_S``, least squares on a 0.02-s grid,
then 0.001 s). Where it explains the differences to ``fit_tolerance``
(relative rms), the boundaries inside ``[t0, t1]`` (or the one nearest its
middle) take its value. Shorter phases are fitted as :data:`MIN_PHASE_S`
long, so they read low, never high; a smooth pulse (half sine, triangle)
reads between its 2-s average and its peak. In curves nothing is fitted (the circle is
shared with ``a_lat`` there): a circle touched only in sub-second curve
entries, with ``accel_g``/``brake_g`` below it, reads low, down to the
largest of ``lateral_g``, ``accel_g`` and ``brake_g``.

Imports numpy, the standard library and :mod:`onboard` modules (classified
log, curves, ISO 8608 classes, errors); :mod:`onboard.plots` and matplotlib
only in :func:`plot_gg`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from onboard.classified_log import ClassifiedLog
from onboard.curves import G_MPS2
from onboard.errors import ConfigError, InputError
from onboard.iso8608 import CLASSES

__all__ = [
    "MAX_FIT_BOUNDARIES", "MIN_PHASE_S", "GGPoints", "PhaseFit", "ProfileSettings",
    "RiderProfile", "check_name", "derive_profile", "fit_constant_accel", "gg_points",
    "lateral_accel_mps2", "phase_weights", "plot_gg", "rider_profile_from_logs", "rider_toml",
]

#: Shortest constant-acceleration phase a fit may give, s.
MIN_PHASE_S = 0.5
#: Longest run (boundaries) that is fitted; longer runs show their acceleration anyway.
MAX_FIT_BOUNDARIES = 8
#: Differences of mean speed below this (m/s per s) count as zero when runs are cut.
_RUN_EPS_MPS2 = 0.01
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$")
_MU = 1.0


@dataclass(frozen=True)
class ProfileSettings:
    """How a profile is derived (see the module docstring).

    ``quantile`` of gg points and curve seconds; ``speed_quantile`` of a
    class's straight seconds, of which it needs ``min_seconds`` (fewer curve
    seconds than that give a warning); ``floor_g``:
    gg points below it (g) do not count; ``cap_margin``: how far (relative)
    below the circle ``accel_g``/``brake_g`` must be to be written;
    ``fit_tolerance``: relative rms residual a constant-acceleration fit must
    reach (0: no fits); ``min_speed_mps``: slower seconds are standstill.
    """

    quantile: float = 0.99
    speed_quantile: float = 0.95
    min_seconds: int = 30
    floor_g: float = 0.05
    cap_margin: float = 0.1
    fit_tolerance: float = 0.01
    min_speed_mps: float = 2.5

    def __post_init__(self) -> None:
        if isinstance(self.min_seconds, bool) or not isinstance(self.min_seconds, int) or (
                self.min_seconds < 1):
            raise ConfigError(f"min_seconds must be a whole number >= 1, got {self.min_seconds!r}")
        for key, lo, hi in (("quantile", 0.5, 1.0), ("speed_quantile", 0.5, 1.0),
                            ("floor_g", 0.0, 0.5), ("cap_margin", 0.0, 0.9),
                            ("fit_tolerance", 0.0, 0.5), ("min_speed_mps", 0.1, 20.0)):
            x = getattr(self, key)
            if isinstance(x, bool) or not isinstance(x, int | float) or not lo <= x <= hi:
                raise ConfigError(f"{key} must be a number in [{lo:g}, {hi:g}], got {x!r}")


def lateral_accel_mps2(speed_mps: np.ndarray, curvature_1pm: np.ndarray) -> np.ndarray:
    """``a_lat = v^2 |c|`` in m/s^2 from speed (m/s) and curvature (1/m)."""
    v = np.asarray(speed_mps, dtype=np.float64)
    return v * v * np.abs(np.asarray(curvature_1pm, dtype=np.float64))


def _tri_integral(x: np.ndarray) -> np.ndarray:
    """``integral_-inf^x max(0, 1 - |u|) du``."""
    x = np.clip(x, -1.0, 1.0)
    return np.where(x < 0.0, 0.5 * (x + 1.0) ** 2, 1.0 - 0.5 * (1.0 - x) ** 2)


def phase_weights(boundary_t_s: np.ndarray, start_s: np.ndarray | float,
                  end_s: np.ndarray | float) -> np.ndarray:
    """Difference of 1-s mean speeds (m/s) at each boundary for 1 m/s^2 on ``[start, end]``.

    A boundary's time is the start of the later of its two seconds;
    ``start_s``/``end_s`` broadcast against a new last axis of boundaries.
    """
    tau = np.asarray(boundary_t_s, dtype=np.float64)
    t0 = np.asarray(start_s, dtype=np.float64)[..., None]
    t1 = np.asarray(end_s, dtype=np.float64)[..., None]
    return _tri_integral(t1 - tau) - _tri_integral(t0 - tau)


@dataclass(frozen=True)
class PhaseFit:
    """A constant ``accel_mps2`` on ``[start_s, end_s]``; ``residual``: relative rms misfit."""

    accel_mps2: float
    start_s: float
    end_s: float
    residual: float


def _grid_fit(tau: np.ndarray, dv: np.ndarray, t0: np.ndarray, t1: np.ndarray
              ) -> tuple[float, float, float, float]:
    a, b = np.meshgrid(t0, t1, indexing="ij")
    g = phase_weights(tau, a, b)
    gg = np.einsum("ijk,ijk->ij", g, g)
    gd = g @ dv
    accel = np.where(gg > 0, gd / np.where(gg > 0, gg, 1.0), 0.0)
    res = np.where(b - a >= MIN_PHASE_S - 1e-9, float(dv @ dv) - accel * gd, np.inf)
    i, j = np.unravel_index(int(np.argmin(res)), res.shape)
    return float(accel[i, j]), float(res[i, j]), float(a[i, j]), float(b[i, j])


def fit_constant_accel(boundary_t_s: np.ndarray, dv_mps: np.ndarray, first_s: float,
                       last_s: float, tolerance: float) -> PhaseFit | None:
    """The constant acceleration that best explains a run of mean-speed differences.

    ``boundary_t_s``/``dv_mps`` hold the run (boundaries ``first_s`` to
    ``last_s``) and its neighbours where they exist. The phase starts within
    1 s of ``first_s``, ends within 1 s of ``last_s`` and lasts at least
    :data:`MIN_PHASE_S`; ``None`` if the relative rms residual exceeds
    ``tolerance``.
    """
    tau = np.asarray(boundary_t_s, dtype=np.float64)
    dv = np.asarray(dv_mps, dtype=np.float64)
    norm = float(dv @ dv)
    if norm == 0.0:
        return None
    coarse = np.arange(-1.0, 1.0 + 1e-9, 0.02)
    _, _, s0, s1 = _grid_fit(tau, dv, first_s + coarse, last_s + coarse)
    fine = np.arange(-0.02, 0.02 + 1e-9, 0.001)
    accel, res, s0, s1 = _grid_fit(tau, dv, s0 + fine, s1 + fine)
    rel = math.sqrt(max(res, 0.0) / norm)
    return PhaseFit(accel, s0, s1, rel) if rel <= tolerance else None


@dataclass(frozen=True, eq=False)
class GGPoints:
    """One gg point per boundary between two moving seconds (module docstring).

    ``t_s`` the boundary (start of the later second), ``lon_mps2``,
    ``lat_mps2`` (>= 0); ``fitted`` where ``lon_mps2`` is a fit's value.
    """

    t_s: np.ndarray
    lon_mps2: np.ndarray
    lat_mps2: np.ndarray
    fitted: np.ndarray

    @property
    def combined_mps2(self) -> np.ndarray:
        """``sqrt(a_lon^2 + a_lat^2)`` in m/s^2."""
        return np.hypot(self.lon_mps2, self.lat_mps2)

    @classmethod
    def concat(cls, parts: Sequence[GGPoints]) -> GGPoints:
        """The points of several logs together."""
        keys = ("t_s", "lon_mps2", "lat_mps2", "fitted")
        if not parts:
            return cls(np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0, dtype=bool))
        return cls(*(np.concatenate([getattr(p, k) for p in parts]) for k in keys))


def _runs(dv: np.ndarray, chain: np.ndarray) -> list[tuple[int, int]]:
    """``(first, last)`` of the maximal runs of same-signed differences within one chain."""
    sign = np.where(np.abs(dv) > _RUN_EPS_MPS2, np.sign(dv), 0.0)
    change = np.flatnonzero((np.diff(sign) != 0) | (np.diff(chain) != 0)) + 1
    starts = np.concatenate(([0], change))
    ends = np.concatenate((change, [sign.size])) - 1
    return [(int(a), int(b)) for a, b in zip(starts, ends, strict=True) if sign[a] != 0]


def gg_points(t_s: np.ndarray, speed_mps: np.ndarray, curvature_1pm: np.ndarray,
              settings: ProfileSettings | None = None) -> GGPoints:
    """gg points of one log: ``t_s`` start of each second (s), ``speed_mps`` its mean
    speed (NaN if unknown), ``curvature_1pm`` its mean |c| in curves (NaN outside)."""
    cfg = settings or ProfileSettings()
    t, v, c = (np.asarray(x, dtype=np.float64) for x in (t_s, speed_mps, curvature_1pm))
    if not (t.shape == v.shape == c.shape and t.ndim == 1):
        raise InputError("t_s, speed_mps and curvature_1pm must be 1-D arrays of one length")
    curve = np.isfinite(c)
    lat = np.where(curve, lateral_accel_mps2(np.nan_to_num(v), np.nan_to_num(c)), 0.0)
    moving = np.isfinite(v) & (v >= cfg.min_speed_mps)
    idx = np.flatnonzero(moving[:-1] & moving[1:] & (np.abs(np.diff(t) - 1.0) < 1e-6))
    dv = v[idx + 1] - v[idx]  # boundary between records idx and idx + 1
    lon, tau = dv.copy(), t[idx + 1]
    fitted = np.zeros(idx.size, dtype=bool)
    # Chains of consecutive boundaries: no fit reaches across a gap.
    chain = np.concatenate(([0], np.cumsum(np.diff(idx) != 1)))
    for a, b in _runs(dv, chain) if idx.size and cfg.fit_tolerance > 0 else []:
        if b - a >= MAX_FIT_BOUNDARIES or np.abs(dv[a:b + 1]).max() < cfg.floor_g * G_MPS2:
            continue
        lo, hi = a - 1, b + 1  # a run is fitted only between two known neighbours
        if lo < 0 or hi >= idx.size or chain[lo] != chain[a] or chain[hi] != chain[b] or (
                curve[idx[lo]:idx[hi] + 2].any()):
            continue
        fit = fit_constant_accel(tau[lo:hi + 1], dv[lo:hi + 1], float(tau[a]), float(tau[b]),
                                 cfg.fit_tolerance)
        if fit is None:
            continue
        sel = np.arange(a, b + 1)
        inside = sel[(tau[sel] >= fit.start_s) & (tau[sel] <= fit.end_s)]
        if inside.size == 0:
            inside = sel[[int(np.argmin(np.abs(tau[sel] - 0.5 * (fit.start_s + fit.end_s))))]]
        inside = inside[np.abs(lon[inside]) < abs(fit.accel_mps2)]
        lon[inside] = fit.accel_mps2
        fitted[inside] = True
    return GGPoints(tau, lon, np.minimum(lat[idx], lat[idx + 1]), fitted)


@dataclass(frozen=True, eq=False)
class RiderProfile:
    """A derived rider; ``accel_g``/``brake_g`` ``None``: not written, the circle bounds it.

    ``speed_mps``: the classes written (A always); ``quantiles_g``: raw
    quantiles of the combined, accelerating and braking points (``None``
    without points); ``class_seconds``: straight seconds per class;
    ``counts``: what was used; ``points``: the gg points.
    """

    name: str
    lateral_g: float
    friction_g: float
    accel_g: float | None
    brake_g: float | None
    speed_mps: dict[str, float]
    quantiles_g: dict[str, float | None]
    class_seconds: dict[str, int]
    counts: dict[str, int]
    settings: ProfileSettings
    warnings: tuple[str, ...] = ()
    points: GGPoints = field(default_factory=lambda: GGPoints.concat([]), repr=False)

    def to_json(self) -> dict[str, Any]:
        """The numbers, counts and settings as plain JSON."""
        keys = ("name", "lateral_g", "friction_g", "accel_g", "brake_g", "speed_mps",
                "quantiles_g", "class_seconds", "counts")
        doc: dict[str, Any] = {k: v.copy() if isinstance(v := getattr(self, k), dict) else v
                               for k in keys}
        doc["settings"] = {k: getattr(self.settings, k) for k in
                           self.settings.__dataclass_fields__}
        doc["warnings"] = list(self.warnings)
        return doc


def check_name(name: str) -> str:
    """``name`` if replay accepts it as a rider name, else :class:`ConfigError`."""
    if not isinstance(name, str) or not _NAME.match(name):
        raise ConfigError(f"rider name {name!r} must be 1-64 letters, digits, '-' or '_', "
                          "starting with a letter or digit (replay puts it in file names)")
    return name


def _quantile(x: np.ndarray, q: float) -> float | None:
    return float(np.quantile(x, q)) / G_MPS2 if x.size else None


def _class_speeds(speed_mps: np.ndarray, class_index: np.ndarray, cfg: ProfileSettings,
                  warnings: list[str]) -> tuple[dict[str, float], dict[str, int]]:
    seconds = {c: int(np.count_nonzero(class_index == k)) for k, c in enumerate(CLASSES)}
    speeds = {c: float(np.quantile(speed_mps[class_index == k], cfg.speed_quantile))
              for k, c in enumerate(CLASSES) if seconds[c] >= cfg.min_seconds}
    if not speeds:
        most = max(seconds, key=lambda c: seconds[c])
        raise InputError(f"no road class has {cfg.min_seconds} straight classified seconds "
                         f"(most: class {most} with {seconds[most]}); lower --min-seconds or "
                         "give longer logs")
    few = [f"{c} ({n} s)" for c, n in seconds.items() if 0 < n < cfg.min_seconds]
    if few:
        warnings.append(f"classes with fewer than {cfg.min_seconds} straight seconds left out: "
                        f"{', '.join(few)}; replay gives them the speed of the next smoother "
                        "class given")
    if "A" not in speeds:
        top = max(speeds, key=lambda c: speeds[c])
        speeds["A"] = speeds[top]
        warnings.append(f"class A has {seconds['A']} straight seconds: A takes the highest class "
                        f"speed found, {speeds[top]:.1f} m/s of class {top}")
    return ({c: speeds[c] for c in CLASSES if c in speeds},
            {c: n for c, n in seconds.items() if n})


def derive_profile(points: GGPoints, curve_lat_mps2: np.ndarray, straight_speed_mps: np.ndarray,
                   straight_class: np.ndarray, name: str, settings: ProfileSettings | None = None,
                   counts: Mapping[str, int] | None = None) -> RiderProfile:
    """The rider from gg points, the curve seconds' ``a_lat`` (m/s^2) and the straight seconds.

    ``straight_speed_mps`` and ``straight_class`` (0..7) describe the moving,
    classified seconds outside curves; ``counts`` are added to the profile's.
    """
    cfg = settings or ProfileSettings()
    lat = np.asarray(curve_lat_mps2, dtype=np.float64)
    if lat.size == 0:
        raise InputError("no curve seconds with a speed: lateral_g needs curves (a lean of at "
                         "least 10 deg at 2.5 m/s or more); give logs of rides with curves")
    warnings = [f"lateral_g from only {lat.size} curve seconds"] if (
        lat.size < cfg.min_seconds) else []
    q, floor = cfg.quantile, cfg.floor_g * G_MPS2
    comb, lon = points.combined_mps2, points.lon_mps2
    raw = {"combined_g": _quantile(comb[comb >= floor], q),
           "accel_g": _quantile(lon[lon >= floor], q), "brake_g": _quantile(-lon[-lon >= floor], q)}
    lateral = float(np.quantile(lat, q)) / G_MPS2
    friction = max(lateral, raw["combined_g"] or 0.0)
    if friction > _MU:
        warnings.append(f"the data give a gg radius of {friction:.3f} g (lateral {lateral:.3f} "
                        f"g); replay allows at most mu = {_MU:g} (thesis Eq. 4.13): both are "
                        f"limited to {_MU:g}")
        friction, lateral = _MU, min(lateral, _MU)
    caps: list[float | None] = []
    for key, what in (("accel_g", "accelerating"), ("brake_g", "braking")):
        value = raw[key]
        if value is None:
            warnings.append(f"no {what} second beyond {cfg.floor_g:g} g: {key} is left to the "
                            "gg circle")
        caps.append(value if value is not None and value < (1 - cfg.cap_margin) * friction
                    else None)
    speeds, seconds = _class_speeds(np.asarray(straight_speed_mps, dtype=np.float64),
                                    np.asarray(straight_class), cfg, warnings)
    used = {"curve_seconds": int(lat.size), "straight_seconds": int(np.size(straight_class)),
            "gg_points": int(comb.size), "combined_points": int(np.count_nonzero(comb >= floor)),
            "accel_points": int(np.count_nonzero(lon >= floor)),
            "brake_points": int(np.count_nonzero(-lon >= floor)),
            "fitted_points": int(np.count_nonzero(points.fitted)), **(counts or {})}
    return RiderProfile(check_name(name), lateral, friction, caps[0], caps[1], speeds, raw,
                        seconds, used, cfg, tuple(warnings), points)


def rider_profile_from_logs(logs: Sequence[ClassifiedLog], settings: ProfileSettings | None = None,
                            name: str | None = None) -> RiderProfile:
    """Pool the logs' seconds and derive the rider (see the module docstring).

    ``name`` defaults to the vehicle id if all logs share one that is a valid
    rider name, else ``"derived"``.
    """
    cfg = settings or ProfileSettings()
    if not logs:
        raise InputError("no classified logs given")
    ids = {log.vehicle_id for log in logs}
    if name is None:
        name = ids.pop() if len(ids) == 1 and _NAME.match(next(iter(ids))) else "derived"
    check_name(name)
    parts, lat, speed, klass = [], [], [], []
    n_seconds = n_moving = 0
    for log in logs:
        recs = log.seconds
        t = np.array([r.t_s for r in recs], dtype=np.float64)
        v = np.array([math.nan if r.speed_mps is None else r.speed_mps for r in recs])
        c = np.array([math.nan if r.curvature_1pm is None else r.curvature_1pm for r in recs])
        k = np.array([-1 if r.road_class is None else CLASSES.index(r.road_class) for r in recs],
                     dtype=np.int64)
        moving = np.isfinite(v) & (v >= cfg.min_speed_mps)
        n_seconds, n_moving = n_seconds + t.size, n_moving + int(moving.sum())
        parts.append(gg_points(t, v, c, cfg))
        lat.append(lateral_accel_mps2(v[moving & np.isfinite(c)], c[moving & np.isfinite(c)]))
        straight = moving & ~np.isfinite(c) & (k >= 0)
        speed.append(v[straight])
        klass.append(k[straight])
    if n_moving == 0:
        raise InputError(f"none of the {n_seconds} seconds of the {len(logs)} logs has a speed "
                         f"of {cfg.min_speed_mps:g} m/s or more: nothing to derive a rider from")
    return derive_profile(GGPoints.concat(parts), np.concatenate(lat), np.concatenate(speed),
                          np.concatenate(klass), name, cfg,
                          {"logs": len(logs), "seconds": n_seconds, "moving_seconds": n_moving})


def rider_toml(profile: RiderProfile) -> str:
    """The rider TOML of :mod:`replay.riders` (``replay track --rider FILE``), with comments."""
    p, s, n = profile, profile.settings, profile.counts
    lines = [
        f"# Rider derived by 'motoprofile onboard rider-profile' from {n.get('logs', 0)} "
        f"classified log{'' if n.get('logs') == 1 else 's'}",
        f"# ({n.get('moving_seconds', 0)} moving seconds, {n['curve_seconds']} in curves): "
        f"quantile {s.quantile:g} of the gg points,",
        f"# speed quantile {s.speed_quantile:g} of the straight seconds of each class with at "
        f"least {s.min_seconds} of them.",
        "# Classes left out take the speed of the next smoother class given.",
        *(f"# warning: {w}" for w in p.warnings),
        "[rider]", f'name = "{p.name}"', f"lateral_g = {p.lateral_g:.3f}",
        f"friction_g = {p.friction_g:.3f}",
        *(f"{k} = {x:.3f}" for k, x in (("accel_g", p.accel_g), ("brake_g", p.brake_g))
          if x is not None),
        "[rider.speed_mps]",
        *(f"{c} = {p.speed_mps[c]:.1f}" for c in CLASSES if c in p.speed_mps),
    ]
    return "\n".join(lines) + "\n"


def plot_gg(profile: RiderProfile, path: str | Path) -> Path:
    """A PNG of the gg points with the circle, ``lateral_g`` and the caps (needs matplotlib)."""
    from onboard.plots import PlotUnavailable

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise PlotUnavailable("the gg plot needs matplotlib: pip install 'motoprofile[plot]'"
                              ) from None
    pts, r = profile.points, profile.friction_g
    fig, ax = plt.subplots(figsize=(5.5, 7.5), layout="constrained")
    ax.scatter(pts.lat_mps2 / G_MPS2, pts.lon_mps2 / G_MPS2, s=5, alpha=0.5, color="#4575b4",
               label=f"gg points, 1 s ({pts.t_s.size})")
    phi = np.linspace(-np.pi / 2, np.pi / 2, 181)
    ax.plot(r * np.cos(phi), r * np.sin(phi), color="#d73027", label=f"friction_g {r:.2f} g")
    ax.axvline(profile.lateral_g, color="#fc8d59", ls="--",
               label=f"lateral_g {profile.lateral_g:.2f} g")
    for value, sign, key in ((profile.accel_g, 1, "accel_g"), (profile.brake_g, -1, "brake_g")):
        if value is not None:
            ax.axhline(sign * value, color="0.4", ls=":", label=f"{key} {value:.2f} g")
    ax.set(xlabel="lateral acceleration (g)", ylabel="longitudinal acceleration (g)",
           aspect="equal", title=f"rider {profile.name}: gg diagram")
    fig.legend(loc="outside lower center", ncol=2, fontsize=8)
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out

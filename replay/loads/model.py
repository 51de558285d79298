"""A reduced vehicle model that turns a road and a speed profile into wheel loads.

Without an MBS tool at hand, users still need load time functions. This is
the half-vehicle of :mod:`onboard.vehicle` (thesis Eq. B.1-B.5) made
nonlinear where loads need it:

- gravity and static preloads, so the tyres carry the weight and can lift
  off: a tyre pushes, never pulls (``F_z = max(0, k_T d + d_T d')`` while the
  deflection ``d`` is positive, else 0);
- dampers from force-over-velocity tables (linear from the vehicle's
  ``*_damping_nspm`` unless the vehicle file has ``[damper.front]`` /
  ``[damper.rear]`` tables with ``velocity_mps`` and ``force_n``; compression
  positive), extended linearly past the table's ends;
- variable speed with longitudinal load transfer: the sprung mass' inertia
  ``m_s a_x`` acts at ``cog_height_m`` and pitches the body (anti-dive and
  anti-squat geometry are not modelled, nor the unsprung masses' share);
- tyre enveloping: each tyre feels the effective road of the tandem-cam
  model (:mod:`replay.loads.tyre`, Schmeitz and Pacejka): two cams with the
  tyre's contour, ``contact_length_m`` (default 0.1 m) times 0.8 apart,
  resting on the road; the unloaded radius of each tyre comes from the
  vehicle file's ``[tyre.front]`` / ``[tyre.rear]`` (default
  :data:`DEFAULT_TYRE_RADIUS_M`). ``contact_length_m = 0`` is a point
  contact. :data:`MODEL_VERSION` names the model in cache keys;
- longitudinal tyre forces from the speed profile, ``F_x = m a_x``: braking
  shared ``brake_front_share`` to the front, driving all at the rear (no
  aerodynamic drag or rolling resistance; no friction limit);
- quasi-steady cornering where the ride has a curvature
  (:mod:`replay.loads.cornering`): the rider holds the lean the trajectory
  needs, the model stands in the plane of the resultant load with gravity
  times the load factor ``1 / cos(phi_i)``, the road's roughness acts on
  along that plane, and each tyre's force splits into ``F_z`` and the lateral
  force ``F_y`` (``fy_front_n``, ``fy_rear_n``; zero on a straight). What it
  leaves out (roll, gyroscopic and steering dynamics, tyre relaxation) is
  listed there.

Integration: classic fourth-order Runge-Kutta at a fixed ``step_s``
(default 1 ms, about 1/70 of the wheel-hop period, where RK4's error is
of order (h w)^4 ~ 1e-4: the energy and frequency-response tests show it),
in a small C kernel (``_halfcar.c``) with a pure-Python twin
(``_reference.py``) that is its specification and its fallback.

Sign conventions: ``F_z`` is the road's push on the tyre (>= 0);
``F_x`` positive drives the bike forward; ``F_y`` positive pushes to the
right (towards the centre of a right-hand curve, like lean and curvature);
suspension force and travel are positive in compression (along the
suspension, so in a curve they carry the load factor) and include the
static preload and sag.

Imports numpy, :mod:`onboard` and the kernels.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from onboard.constants import G_MPS2
from onboard.dampers import DamperCurve
from onboard.vehicle import Vehicle, default_vehicle, load_vehicle, mass_damping_stiffness
from replay.errors import LoadModelError
from replay.loads import _reference
from replay.loads.cornering import cornering_state, project_road
from replay.loads.tyre import TandemCam, TyreError, effective_road_m, tandem_cam_from_table

try:
    from replay.loads import _halfcar  # type: ignore[attr-defined]
except ImportError:  # no compiler at install time: the fallback gives the same numbers
    _halfcar = None

__all__ = [
    "DEFAULT_TYRE_RADIUS_M",
    "G_MPS2",
    "KERNEL",
    "MODEL_VERSION",
    "DamperTable",
    "LoadModel",
    "LoadModelError",
    "LoadTimeFunctions",
    "load_model",
    "simulate_loads",
]

KERNEL = "c" if _halfcar is not None else "python"
#: Version of the model's physics, part of every cached result's key:
#: 1 = point contact averaged over the contact length; 2 = tandem-cam enveloping;
#: 3 = quasi-steady cornering (:mod:`replay.loads.cornering`), and the acceleration
#: of a constant speed exactly zero (it was a 1e-12 m/s^2 rounding residue).
MODEL_VERSION = 3
#: Unloaded tyre radius where the vehicle file gives none: a 17-19 inch
#: motorcycle tyre (120/70 R19 front 0.325 m, 170/60 R17 rear 0.318 m).
DEFAULT_TYRE_RADIUS_M = 0.32



@dataclass(frozen=True)
class DamperTable:
    """Damper force in N (compression positive) over travel velocity in m/s."""

    velocity_mps: tuple[float, ...]
    force_n: tuple[float, ...]

    def __post_init__(self) -> None:
        v, f = np.asarray(self.velocity_mps, float), np.asarray(self.force_n, float)
        if v.ndim != 1 or v.size < 2 or v.size != f.size:
            raise LoadModelError("a damper table needs at least two (velocity, force) pairs")
        if not (np.all(np.isfinite(v)) and np.all(np.isfinite(f))) or np.any(np.diff(v) <= 0):
            raise LoadModelError("damper table velocities must be finite and increasing")

    @staticmethod
    def linear(damping_nspm: float) -> DamperTable:
        """``F = d v`` as a two-point table."""
        return DamperTable((-1.0, 1.0), (-damping_nspm, damping_nspm))

    @staticmethod
    def of(curve: DamperCurve) -> DamperTable:
        """The table of a vehicle's :class:`onboard.dampers.DamperCurve`."""
        return DamperTable(curve.velocity_mps, curve.force_n)

    def force(self, velocity_mps: np.ndarray) -> np.ndarray:
        """Force at velocities (vectorised, same rule as the kernels)."""
        return np.array([_reference.damper_force(float(x), self.velocity_mps, self.force_n)
                         for x in np.atleast_1d(velocity_mps)])


@dataclass(frozen=True)
class LoadModel:
    """Vehicle, dampers, tyres and the settings of the load simulation.

    ``tyre_front`` / ``tyre_rear`` default to a tandem cam of
    :data:`DEFAULT_TYRE_RADIUS_M` with ``contact_length_m``; with
    ``contact_length_m = 0`` both tyres are point contacts.
    """

    vehicle: Vehicle
    damper_front: DamperTable
    damper_rear: DamperTable
    brake_front_share: float = 0.7
    step_s: float = 1e-3
    contact_length_m: float = 0.1
    tyre_front: TandemCam | None = None
    tyre_rear: TandemCam | None = None

    def __post_init__(self) -> None:
        if not 0.0 <= self.brake_front_share <= 1.0:
            raise LoadModelError("brake_front_share must be between 0 and 1")
        if not 0.0 <= self.contact_length_m <= 0.5:
            raise LoadModelError("contact_length_m must be between 0 and 0.5 m")
        if not 0 < self.step_s <= 2e-3:
            raise LoadModelError("step_s must be in (0, 2 ms]: the tyre modes need it")
        for name in ("tyre_front", "tyre_rear"):
            if getattr(self, name) is None:
                object.__setattr__(self, name, TandemCam(DEFAULT_TYRE_RADIUS_M,
                                                         self.contact_length_m))

    @property
    def point_contact(self) -> bool:
        """True where the tyres feel the road at a point (``contact_length_m = 0``)."""
        return self.contact_length_m == 0.0

    @staticmethod
    def default(vehicle: Vehicle | None = None) -> LoadModel:
        """The vehicle's dampers (its tables, else its linear coefficients) and the
        shipped vehicle's tyres (``[tyre.*]`` of ``default_vehicle.toml``)."""
        v = vehicle or default_vehicle()
        return LoadModel(v, DamperTable.of(v.damper_curve("front")),
                         DamperTable.of(v.damper_curve("rear")), **_default_tyres())

    def key(self) -> dict[str, Any]:
        """Everything that changes a simulated result, for cache keys."""
        assert self.tyre_front is not None and self.tyre_rear is not None
        return {"version": MODEL_VERSION, "vehicle": self.vehicle.fingerprint(),
                "kernel": self.parameters().tolist(),
                "dampers": [list(self.damper_front.velocity_mps), list(self.damper_front.force_n),
                            list(self.damper_rear.velocity_mps), list(self.damper_rear.force_n)],
                "step_s": self.step_s, "brake_front_share": self.brake_front_share,
                "contact_m": self.contact_length_m,
                "tyres": [self.tyre_front.key(), self.tyre_rear.key()]}

    def static_loads_n(self) -> tuple[float, float]:
        """Front and rear tyre loads at rest on a flat road."""
        v = self.vehicle
        p = v.wheelbase_m
        front = v.sprung_mass_kg * G_MPS2 * v.cog_to_rear_m / p + v.front_unsprung_mass_kg * G_MPS2
        rear = v.sprung_mass_kg * G_MPS2 * v.cog_to_front_m / p + v.rear_unsprung_mass_kg * G_MPS2
        return front, rear

    def parameters(self) -> np.ndarray:
        """The kernel's parameter vector (layout in ``_reference.py``)."""
        v = self.vehicle
        p = v.wheelbase_m
        sprung_f = v.sprung_mass_kg * G_MPS2 * v.cog_to_rear_m / p
        sprung_r = v.sprung_mass_kg * G_MPS2 * v.cog_to_front_m / p
        f_front, f_rear = self.static_loads_n()
        # Static spring preload: what the damper does not carry at rest.
        c_f0 = (sprung_f - self.damper_front.force(np.array([0.0]))[0]) / v.front_stiffness_npm
        c_r0 = (sprung_r - self.damper_rear.force(np.array([0.0]))[0]) / v.rear_stiffness_npm
        return np.array([
            v.sprung_mass_kg, v.pitch_inertia_kgm2, v.front_unsprung_mass_kg,
            v.rear_unsprung_mass_kg, v.cog_to_front_m, v.cog_to_rear_m,
            v.front_stiffness_npm, v.rear_stiffness_npm, v.k_tyre_front_npm, v.k_tyre_rear_npm,
            v.tyre_damping_nspm, G_MPS2, v.cog_height_m, c_f0, c_r0,
            f_front / v.k_tyre_front_npm, f_rear / v.k_tyre_rear_npm,
        ], dtype=np.float64)


_LOADS_KEYS = {"brake_front_share", "step_s", "contact_length_m"}


def _tyres(data: dict[str, Any], source: str, contact_length_m: float) -> dict[str, Any]:
    table = data.get("tyre", {})
    if not isinstance(table, dict) or set(table) - {"front", "rear"}:
        raise TyreError(f"{source}: [tyre] holds only [tyre.front] and [tyre.rear]")
    return {f"tyre_{end}": tandem_cam_from_table(t, f"{source}: [tyre.{end}]",
                                                 contact_length_m)
            for end, t in table.items()}


def _default_tyres() -> dict[str, Any]:
    from importlib import resources

    text = resources.files("onboard").joinpath("data/default_vehicle.toml").read_text("utf-8")
    return _tyres(tomllib.loads(text), "default_vehicle.toml", 0.1)


def load_model(path: str | Path | None = None, **overrides: Any) -> LoadModel:
    """A load model from a vehicle TOML (``[vehicle]``, optional ``[damper.*]``,
    ``[tyre.*]``, ``[loads]``).

    ``[loads]`` may set ``brake_front_share``, ``step_s`` and ``contact_length_m``;
    ``[tyre.front]`` / ``[tyre.rear]`` the tyre's ``unloaded_radius_m`` and the
    optional keys of :func:`replay.loads.tyre.tandem_cam_from_table`.
    """
    if path is None:
        model = LoadModel.default()
    else:
        vehicle = load_vehicle(path)
        source = str(path)
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
        settings = data.get("loads", {})
        unknown = set(settings) - _LOADS_KEYS
        if unknown:
            raise LoadModelError(f"{path}: unknown key(s) {sorted(unknown)} in [loads]")
        contact = float(settings.get("contact_length_m", 0.1))
        model = LoadModel(vehicle, DamperTable.of(vehicle.damper_curve("front")),
                          DamperTable.of(vehicle.damper_curve("rear")), **settings,
                          **_tyres(data, source, contact))
    if overrides:
        unknown = set(overrides) - _LOADS_KEYS
        if unknown:
            raise LoadModelError(f"unknown load-model setting(s) {sorted(unknown)}")
        fields_ = {"brake_front_share": model.brake_front_share, "step_s": model.step_s,
                   "contact_length_m": model.contact_length_m, **overrides}
        contact = float(fields_["contact_length_m"])
        tyres: dict[str, Any] = {name: dataclasses.replace(cam, contact_length_m=contact)
                 for name, cam in (("tyre_front", model.tyre_front),
                                   ("tyre_rear", model.tyre_rear)) if cam is not None}
        model = LoadModel(model.vehicle, model.damper_front, model.damper_rear, **fields_,
                          **tyres)
    return model


@dataclass(frozen=True)
class LoadTimeFunctions:
    """Simulated signals at ``fs_hz`` (columns of the decoded-signal contract and more)."""

    fs_hz: float
    columns: dict[str, np.ndarray] = field(repr=False)
    lift_off_s: tuple[float, float] = (0.0, 0.0)
    #: The ride ended where the front wheel reached the road's end, before
    #: the speed profile did (``simulate_loads(..., until_road_end=True)``).
    stopped_at_road_end: bool = False

    @property
    def t_s(self) -> np.ndarray:
        """Sample times in s."""
        return self.columns["t_s"]


def _segment_slope(s: np.ndarray, z: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Slope dz/ds of the piecewise-linear road at positions ``x`` (0 outside)."""
    i = np.clip(np.searchsorted(s, x, side="right") - 1, 0, s.size - 2)
    slope = np.diff(z) / np.diff(s)
    out = slope[i]
    out[(x < s[0]) | (x > s[-1])] = 0.0
    return out


def simulate_loads(model: LoadModel, road_s_m: np.ndarray, road_z_m: np.ndarray,
                   t_s: np.ndarray, speed_mps: np.ndarray, *,
                   curvature_1pm: np.ndarray | None = None, out_fs_hz: float | None = None,
                   kernel: str | None = None, until_road_end: bool = False
                   ) -> LoadTimeFunctions:
    """Ride the road with a speed profile; return the load time functions.

    Parameters
    ----------
    road_s_m, road_z_m:
        Road elevation (m) over distance (m, increasing), linear in between.
    t_s, speed_mps:
        Speed profile (s, m/s), linear in between; the rear wheel starts at
        the road's first point, the front one a wheelbase ahead.
    curvature_1pm:
        Optional path curvature on the road grid (1/m, positive right): the
        ride corners quasi-steadily where it is not zero (taken at the centre
        of gravity; lean ``atan(v^2 c / g)`` with the vehicle's tyre-width
        correction, lateral tyre forces, load factor, see
        :mod:`replay.loads.cornering`). Without it, or where it is zero, the
        straight-line model, bit for bit.
    out_fs_hz:
        Output rate (default: every integration step). Must divide the step rate.
    until_road_end:
        What to do with a speed profile that takes the front wheel past the
        road's end: refuse it (default), or end the ride at the last
        integration step with the front wheel still on the road. This is
        the one definition of where a ride ends: positions come from the
        speed integrated here, never from a distance column of the input,
        so a ride cut here always fits its road.
    """
    s = np.asarray(road_s_m, np.float64)
    z = np.asarray(road_z_m, np.float64)
    t_in = np.asarray(t_s, np.float64)
    v_in = np.asarray(speed_mps, np.float64)
    if s.ndim != 1 or s.size < 2 or s.size != z.size or np.any(np.diff(s) <= 0):
        raise LoadModelError("the road needs increasing distances and one elevation each")
    if not (np.all(np.isfinite(z)) and np.all(np.isfinite(v_in)) and np.all(np.isfinite(t_in))):
        raise LoadModelError("road and speed profile must be finite (fill gaps first)")
    if t_in.size < 2 or t_in.size != v_in.size or np.any(np.diff(t_in) <= 0) or np.any(v_in < 0):
        raise LoadModelError("the speed profile needs increasing times and speeds >= 0")
    # What each tyre feels: the tandem cams' effective road (or the road itself).
    sf, zf = effective_road_m(s, z, None if model.point_contact else model.tyre_front)
    if model.tyre_rear == model.tyre_front or model.point_contact:
        sr, zr = (sf, zf) if not model.point_contact else (s, z)
    else:
        sr, zr = effective_road_m(s, z, model.tyre_rear)
    h = model.step_s
    n = math.floor((t_in[-1] - t_in[0]) / h)
    if n < 1:
        raise LoadModelError("the speed profile is shorter than one integration step")
    th = t_in[0] + 0.5 * h * np.arange(2 * n + 1)
    vh = np.interp(th, t_in, v_in)
    # Position by the trapezoid rule on the half-step grid (exact for linear speed).
    xh = np.concatenate([[0.0], np.cumsum(0.5 * (vh[1:] + vh[:-1]) * (0.5 * h))])
    p = model.vehicle.wheelbase_m
    stopped = bool(until_road_end and s[0] + xh[-1] + p > s[-1])
    if stopped:
        # Full steps whose front-wheel position is still on the road.
        n = int(np.searchsorted(s[0] + xh[0::2] + p, s[-1], side="right")) - 1
        if n < 1:
            raise LoadModelError(f"a road of {s[-1] - s[0]:.2f} m is shorter than the "
                                 f"wheelbase ({p:.2f} m) plus one integration step")
        th, vh, xh = th[: 2 * n + 1], vh[: 2 * n + 1], xh[: 2 * n + 1]
    x_rear = s[0] + xh
    x_front = x_rear + p
    if x_front[-1] > s[-1] + 1e-9:
        raise LoadModelError(f"the ride needs {x_front[-1] - s[0]:.1f} m of road (including "
                             f"the wheelbase), the road has {s[-1] - s[0]:.1f} m: shorten the "
                             "speed profile or end the ride at the road's end "
                             "(until_road_end)")
    u = np.empty((2 * n + 1, 4))
    u[:, 0] = np.interp(x_front, sf, zf)
    u[:, 1] = _segment_slope(sf, zf, x_front) * vh
    u[:, 2] = np.interp(x_rear, sr, zr)
    u[:, 3] = _segment_slope(sr, zr, x_rear) * vh
    # Heights are taken from the rear tyre's start; the bike starts in static
    # equilibrium on whatever the front tyre stands on (a linear solve: the
    # springs are linear and nothing lifts off at rest).
    u[:, 0] -= u[0, 2]
    u[:, 2] -= u[0, 2]
    ax = np.gradient(vh, 0.5 * h)  # the half-step grid is uniform: constant speed, a = 0
    # Quasi-steady cornering (replay.loads.cornering): the model stands in the load
    # plane, gravity times the load factor, the roughness projected onto that plane.
    veh = model.vehicle
    c_cog = (np.zeros_like(vh) if curvature_1pm is None else
             np.interp(x_rear + veh.cog_to_rear_m, s, np.asarray(curvature_1pm, np.float64)))
    corner = cornering_state(vh, c_cog, tyre_crown_radius_m=veh.tyre_crown_radius_m,
                             cog_height_m=veh.cog_height_m)
    if not corner.straight:
        for col in (0, 2):
            u[:, col], u[:, col + 1] = project_road(u[:, col], u[:, col + 1],
                                                    corner.load_factor, 0.5 * h)
    nz = np.ascontiguousarray(corner.load_factor)
    params = model.parameters()
    state = np.zeros(8)
    _, _, k_mat = mass_damping_stiffness(model.vehicle)
    force = np.array([0.0, 0.0, model.vehicle.k_tyre_front_npm * u[0, 0], 0.0])
    if nz[0] != 1.0:  # a ride that starts in a curve starts settled under its load factor
        force -= (nz[0] - 1.0) * G_MPS2 * np.array([veh.sprung_mass_kg, 0.0,
                                                    veh.front_unsprung_mass_kg,
                                                    veh.rear_unsprung_mass_kg])
    state[:4] = np.linalg.solve(k_mat, force)
    out = np.zeros((n + 1, 6))
    which = kernel or KERNEL
    df, dr = model.damper_front, model.damper_rear
    if which == "c" and _halfcar is not None:
        _halfcar.run(params, np.ascontiguousarray(u), np.ascontiguousarray(ax), nz,
                     np.asarray(df.velocity_mps, float), np.asarray(df.force_n, float),
                     np.asarray(dr.velocity_mps, float), np.asarray(dr.force_n, float),
                     state, h, out)
    elif which in ("c", "python"):
        rows = [[0.0] * 6 for _ in range(out.shape[0])]
        st = [float(x) for x in state]
        _reference.run(params.tolist(), u.tolist(), ax.tolist(), nz.tolist(),
                       [df.velocity_mps, df.force_n, dr.velocity_mps, dr.force_n], st, h, rows)
        out = np.array(rows)
    else:
        raise LoadModelError(f"unknown kernel {which!r}; 'c' or 'python'")
    step_hz = 1.0 / h
    fs = out_fs_hz or step_hz
    ratio = step_hz / fs
    if abs(ratio - round(ratio)) > 1e-9:
        raise LoadModelError(f"out_fs_hz must divide the step rate {step_hz:g} Hz")
    take = slice(0, None, round(ratio))
    t_out = th[0::2][take] - t_in[0]
    v_out = vh[0::2][take]
    ax_out = ax[0::2][take]
    m_tot = model.vehicle.total_mass_kg
    fx_total = m_tot * ax_out
    braking = fx_total < 0
    fx_front = np.where(braking, model.brake_front_share * fx_total, 0.0)
    fx_rear = fx_total - fx_front
    o = out[take]
    # The tyres' in-plane forces split into the ground frame: F_z = F cos(phi_i) and
    # F_y = F sin(phi_i) (on a straight F_z = F and F_y = 0, bit for bit).
    n_out = corner.load_factor[0::2][take]
    tan_out = corner.tan_load_angle[0::2][take]
    cols = {
        "t_s": t_out, "speed_mps": v_out, "susp_front_m": o[:, 4], "susp_rear_m": o[:, 5],
        "lean_rad": corner.lean_rad[0::2][take], "fx_front_n": fx_front,
        "fz_front_n": o[:, 0] / n_out, "fx_rear_n": fx_rear, "fz_rear_n": o[:, 1] / n_out,
        "fs_front_n": o[:, 2], "fs_rear_n": o[:, 3], "s_m": xh[0::2][take],
        "fy_front_n": o[:, 0] * tan_out / n_out, "fy_rear_n": o[:, 1] * tan_out / n_out,
    }
    lift = (float(np.sum(out[:, 0] <= 0) * h), float(np.sum(out[:, 1] <= 0) * h))
    return LoadTimeFunctions(fs_hz=fs, columns=cols, lift_off_s=lift,
                             stopped_at_road_end=stopped)

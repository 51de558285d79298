"""The half-vehicle (4-DOF in-plane) model of thesis Appendix B.

Degrees of freedom ``x = (z_s, theta_s, z_ft, z_rr)``: heave of the sprung
mass at its centre of gravity (m, up positive), pitch (rad, positive lifts
the front), vertical motion of the front and rear unsprung masses (m).
Front wheel at distance ``a`` ahead of the COG, rear at ``b`` behind, the
wheelbase ``p = a + b``. The road ``z_R`` enters through the tyres, the rear
one delayed by ``tau = p / v`` (Eq. B.5).

Sign of the suspension signal: thesis Eq. B.7/B.8 define the spring
displacement ``s_ft = z_s + a theta - z_ft`` (positive = extension). The
decoded-signal contract carries *compression* (positive = wheel towards the
body), so ``susp_front_m = -s_ft * front_travel_ratio`` in that contract;
:mod:`onboard.transfer` works with compression throughout.

The vehicle file is TOML with a ``[vehicle]`` table; keys are those of
docs/architecture.md §4.5, SI units in the names, stiffness and damping reduced to wheel
travel (Table B.1). A default vehicle ships as ``onboard/data/default_vehicle.toml``.
Optional ``[damper.front]`` / ``[damper.rear]`` tables give each damper's
force over velocity (:mod:`onboard.dampers`); the classifier then uses them
instead of ``*_damping_nspm``, which stays the linear fallback (and the
damping of tools that need a linear model).

Fingerprint: parameters added after the first release (the damper tables)
enter it only when they are set, so a vehicle file that does not use them
keeps the fingerprint it always had.

Imports only numpy, the standard library and :mod:`onboard` modules
``errors``, ``fileio`` and ``dampers``.
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from collections.abc import Mapping
from dataclasses import MISSING, asdict, dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from onboard.dampers import DamperCurve, damper_curve_from_table
from onboard.errors import ConfigError
from onboard.fileio import FileErrors, read_toml

__all__ = [
    "Vehicle",
    "default_vehicle",
    "load_vehicle",
    "mass_damping_stiffness",
    "vehicle_fingerprint",
    "vehicle_from_dict",
]


@dataclass(frozen=True)
class Vehicle:
    """Parameters of the half-vehicle model (thesis Table B.1), SI units.

    Front/rear tyre stiffness default to ``tyre_stiffness_npm`` when not
    given; travel ratios are sensor stroke per wheel travel (1 = the sensor
    measures wheel travel directly). ``tyre_crown_radius_m`` switches on
    the curve detector's tyre-width correction of the banking angle (0 =
    none); ``cog_height_m`` is used by that correction and by replay's load
    model for longitudinal load transfer (0 = none). ``damper_front`` and
    ``damper_rear`` are the optional damper tables (:class:`DamperCurve`).
    """

    name: str
    sprung_mass_kg: float
    pitch_inertia_kgm2: float
    front_unsprung_mass_kg: float
    rear_unsprung_mass_kg: float
    cog_to_front_m: float
    cog_to_rear_m: float
    front_stiffness_npm: float
    rear_stiffness_npm: float
    front_damping_nspm: float
    rear_damping_nspm: float
    tyre_stiffness_npm: float
    tyre_damping_nspm: float
    front_tyre_stiffness_npm: float | None = None
    rear_tyre_stiffness_npm: float | None = None
    front_travel_ratio: float = 1.0
    rear_travel_ratio: float = 1.0
    tyre_crown_radius_m: float = 0.0
    cog_height_m: float = 0.0
    damper_front: DamperCurve | None = None
    damper_rear: DamperCurve | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise ConfigError(f"vehicle name must be a string, got {self.name!r}")
        for f in fields(self):
            if f.name in _DAMPERS:
                value = getattr(self, f.name)
                if value is not None and not isinstance(value, DamperCurve):
                    raise ConfigError(f"vehicle {f.name} must be a DamperCurve or None")
                continue
            if f.name == "name":
                continue
            value = getattr(self, f.name)
            if value is None:
                continue
            if not isinstance(value, int | float) or isinstance(value, bool):
                raise ConfigError(f"vehicle {f.name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ConfigError(f"vehicle {f.name} must be finite, got {value!r}")
            positive = f.name not in ("tyre_crown_radius_m", "cog_height_m")
            if positive and value <= 0:
                raise ConfigError(f"vehicle {f.name} must be > 0, got {value!r}")
            if not positive and value < 0:
                raise ConfigError(f"vehicle {f.name} must be >= 0, got {value!r}")
            # 272 and 272.0 are the same vehicle and must share a fingerprint.
            object.__setattr__(self, f.name, float(value))
        if self.tyre_crown_radius_m > 0 and self.cog_height_m <= 2 * self.tyre_crown_radius_m:
            raise ConfigError("vehicle cog_height_m must exceed twice tyre_crown_radius_m "
                              "for the tyre-width correction (or set tyre_crown_radius_m = 0)")

    @property
    def wheelbase_m(self) -> float:
        """Wheelbase ``p = a + b`` in m."""
        return self.cog_to_front_m + self.cog_to_rear_m

    @property
    def k_tyre_front_npm(self) -> float:
        """Front tyre radial stiffness in N/m."""
        return self.front_tyre_stiffness_npm or self.tyre_stiffness_npm

    @property
    def k_tyre_rear_npm(self) -> float:
        """Rear tyre radial stiffness in N/m."""
        return self.rear_tyre_stiffness_npm or self.tyre_stiffness_npm

    @property
    def total_mass_kg(self) -> float:
        """Sprung plus both unsprung masses in kg."""
        return self.sprung_mass_kg + self.front_unsprung_mass_kg + self.rear_unsprung_mass_kg

    @property
    def has_damper_tables(self) -> bool:
        """True if the vehicle file gave a damper table for either end."""
        return self.damper_front is not None or self.damper_rear is not None

    def damper_curve(self, end: str) -> DamperCurve:
        """The damper of ``"front"`` or ``"rear"``: its table, else ``F = d v``."""
        if end not in ("front", "rear"):
            raise ConfigError(f"damper end must be 'front' or 'rear', got {end!r}")
        table = self.damper_front if end == "front" else self.damper_rear
        linear = self.front_damping_nspm if end == "front" else self.rear_damping_nspm
        return table if table is not None else DamperCurve.linear(linear)

    def fingerprint(self) -> str:
        """sha256 hex of the canonical parameters: names the model in a classified log."""
        return vehicle_fingerprint(self._parameters())

    def _parameters(self) -> dict[str, Any]:
        d: dict[str, Any] = {f.name: getattr(self, f.name) for f in fields(self)
                             if f.name not in _DAMPERS}
        for key in _DAMPERS:
            curve = getattr(self, key)
            if curve is not None:
                d[key] = curve.to_table()
        return d

    def replace(self, **changes: Any) -> Vehicle:
        """A copy with some parameters changed (validated again)."""
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        unknown = set(changes) - set(d)
        if unknown:
            raise ConfigError(f"unknown vehicle parameter(s) {sorted(unknown)}")
        d.update(changes)
        return Vehicle(**d)

    def to_toml(self) -> str:
        """The vehicle as TOML: the ``[vehicle]`` table and any ``[damper.*]`` tables
        (the file format of :func:`load_vehicle`)."""
        lines = ["[vehicle]"]
        for key, value in asdict(self).items():
            if value is None or key in _DAMPERS:
                continue
            if isinstance(value, str):
                # TOML basic strings take any Unicode scalar; JSON's surrogate-pair
                # escapes of astral characters are not valid TOML, DEL must be escaped.
                text = json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
            else:
                text = json.dumps(value)
            lines.append(f"{key} = {text}")
        for key in _DAMPERS:
            curve = getattr(self, key)
            if curve is not None:
                lines += ["", f"[damper.{key.removeprefix('damper_')}]",
                          f"velocity_mps = {json.dumps(list(curve.velocity_mps))}",
                          f"force_n = {json.dumps(list(curve.force_n))}"]
        return "\n".join(lines) + "\n"


#: Fields that are not [vehicle] keys: the damper tables of ``[damper.front/rear]``.
_DAMPERS = ("damper_front", "damper_rear")


def vehicle_fingerprint(parameters: Mapping[str, Any]) -> str:
    """sha256 hex of the canonical JSON (sorted keys, no spaces) of ``parameters``."""
    text = json.dumps(parameters, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def vehicle_from_dict(table: dict[str, object], source: str = "vehicle",
                      dampers: Mapping[str, object] | None = None) -> Vehicle:
    """Build a :class:`Vehicle` from a ``[vehicle]`` table (and an optional
    ``[damper]`` table with ``front`` / ``rear`` sub-tables), naming what is wrong."""
    known = {f.name for f in fields(Vehicle)} - set(_DAMPERS)
    required = {f.name for f in fields(Vehicle) if f.default is MISSING}
    unknown = sorted(set(table) - known)
    if unknown:
        raise ConfigError(
            f"{source}: unknown key(s) {unknown} in [vehicle]; known keys are {sorted(known)}"
        )
    missing = sorted(required - set(table))
    if missing:
        raise ConfigError(f"{source}: missing key(s) {missing} in [vehicle]")
    curves: dict[str, DamperCurve] = {}
    if dampers is not None:
        if not isinstance(dampers, Mapping):
            raise ConfigError(f"{source}: [damper] must hold tables [damper.front] and/or "
                              "[damper.rear]")
        wrong = sorted(set(dampers) - {"front", "rear"})
        if wrong:
            raise ConfigError(f"{source}: unknown table(s) {wrong} in [damper]; "
                              "use [damper.front] and [damper.rear]")
        for end, t in dampers.items():
            curves[f"damper_{end}"] = damper_curve_from_table(t, f"{source}: [damper.{end}]")
    try:
        return Vehicle(**table, **curves)  # type: ignore[arg-type]
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None



#: How :func:`load_vehicle` reports a file it cannot use (:mod:`onboard.fileio`).
_VEHICLE_FILE = FileErrors(ConfigError, "vehicle file", invalid_message="not a valid TOML file",
                          undecodable_is_invalid=True)


def load_vehicle(path: str | Path) -> Vehicle:
    """Read a vehicle TOML file, with its damper tables if any.

    The file is described in docs/architecture.md §4.5 "Vehicle file".
    """
    p = Path(path)
    data = read_toml(p, _VEHICLE_FILE)
    table = data.get("vehicle")
    if not isinstance(table, dict):
        raise ConfigError(f"{p}: no [vehicle] table; see the default vehicle for the keys")
    return vehicle_from_dict(table, source=str(p), dampers=data.get("damper"))


def default_vehicle() -> Vehicle:
    """The shipped default: a large adventure motorcycle with rider.

    See ``onboard/data/default_vehicle.toml`` for where each number comes from.
    """
    text = resources.files("onboard").joinpath("data/default_vehicle.toml").read_text("utf-8")
    data = tomllib.loads(text)
    return vehicle_from_dict(data["vehicle"], source="default_vehicle.toml",
                             dampers=data.get("damper"))


def mass_damping_stiffness(vehicle: Vehicle) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass, damping and stiffness matrices of Eq. B.2-B.4 (SI units).

    Derived from the energies of the two suspension elements acting on
    ``z_s + a theta - z_ft`` and ``z_s - b theta - z_rr`` and the two tyres on
    ``z_ft - z_R`` and ``z_rr - z_R(t - tau)``. The front and rear tyre may
    differ in stiffness (Eq. B.4 has one ``k_T``); tyre damping is shared.
    """
    v = vehicle
    a, b = v.cog_to_front_m, v.cog_to_rear_m
    m = np.diag([v.sprung_mass_kg, v.pitch_inertia_kgm2, v.front_unsprung_mass_kg,
                 v.rear_unsprung_mass_kg])

    def coupling(cf: float, cr: float, tf: float, tr: float) -> np.ndarray:
        return np.array(
            [
                [cf + cr, cf * a - cr * b, -cf, -cr],
                [cf * a - cr * b, cf * a**2 + cr * b**2, -cf * a, cr * b],
                [-cf, -cf * a, cf + tf, 0.0],
                [-cr, cr * b, 0.0, cr + tr],
            ]
        )

    d = coupling(v.front_damping_nspm, v.rear_damping_nspm, v.tyre_damping_nspm,
                 v.tyre_damping_nspm)
    k = coupling(v.front_stiffness_npm, v.rear_stiffness_npm, v.k_tyre_front_npm,
                 v.k_tyre_rear_npm)
    return m, d, k

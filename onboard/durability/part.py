"""Part files (TOML) with an S-N curve, load units, and the life of a part.

A part file::

    [part]                       # optional
    name = "front axle clamp"
    source = "where the curve comes from (test report, FKM estimate, illustrative)"
    load = "fz_front_n"          # the load column the curve is for (optional)

    [sn_curve]
    amplitude_at_knee = 900.0    # S_D, in the load's unit
    cycles_at_knee = 1e6         # N_D
    slope = 5.0                  # k
    slope_after_knee = 9.0       # optional: k2 of Miner-Haibach (default 2k - 1)
    mean_stress_sensitivity = 0.25   # optional: M of the FKM transformation (default 0)
    unit = "N"                   # optional: unit of amplitude_at_knee

Units: motoprofile names a column's unit in its suffix (``fz_front_n`` is in
N, ``m_front_nm`` in N m, ``_kn`` kN, ``_knm`` kN m; :func:`column_unit`).
A part whose ``unit`` is not the load's is refused with a message that says
which is which (an S-N curve in kN against a load in N would be 1000 times
off); without ``unit`` the curve is taken to be in the load's unit.

Life: a ride of ``ride`` km (or h) with damage ``D`` lasts ``ride / D`` km,
and ``target`` km does ``D target / ride``: :func:`extrapolate_life`.
:func:`ride_distance_m` integrates ``speed_mps`` over ``t_s``.

The shipped :data:`EXAMPLE_PART` is illustrative, not a real part.

Imports numpy, the sibling modules, :mod:`onboard.errors` and :mod:`onboard.fileio` only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from onboard.durability.sn_curve import SNCurve
from onboard.errors import ConfigError, InputError
from onboard.fileio import FileErrors, read_toml

__all__ = [
    "EXAMPLE_PART",
    "Life",
    "Part",
    "check_unit",
    "column_unit",
    "extrapolate_life",
    "load_part",
    "parse_part",
    "ride_distance_m",
    "ride_duration_s",
]

#: An illustrative part for the front tyre load (``onboard/data/example-part.toml``).
EXAMPLE_PART = Path(__file__).resolve().parent.parent / "data" / "example-part.toml"

_SN_KEYS = {"amplitude_at_knee", "cycles_at_knee", "slope", "slope_after_knee",
            "mean_stress_sensitivity", "unit"}
_SN_REQUIRED = ("amplitude_at_knee", "cycles_at_knee", "slope")
_PART_KEYS = {"name", "source", "load", "notes"}

# Suffix of a column name -> its unit (longest suffix first).
_SUFFIX_UNITS = (
    ("_knm", "kN m"), ("_nm", "N m"), ("_kn", "kN"), ("_n", "N"), ("_mps2", "m/s^2"),
    ("_mps", "m/s"), ("_rad", "rad"), ("_deg", "deg"), ("_1pm", "1/m"), ("_m", "m"),
    ("_s", "s"), ("_hz", "Hz"), ("_mpa", "MPa"), ("_pa", "Pa"),
)
# Ways of writing a unit -> the way column_unit writes it.
_ALIASES = {"nm": "N m", "n*m": "N m", "n m": "N m", "n.m": "N m", "n·m": "N m",
            "knm": "kN m", "kn*m": "kN m", "kn m": "kN m", "kn.m": "kN m", "kn·m": "kN m",
            "n": "N", "kn": "kN", "mpa": "MPa", "pa": "Pa", "m/s": "m/s", "m": "m"}
_SCALE = {"N": ("force", 1.0), "kN": ("force", 1e3), "N m": ("moment", 1.0),
          "kN m": ("moment", 1e3), "Pa": ("stress", 1.0), "MPa": ("stress", 1e6)}


def column_unit(name: str) -> str | None:
    """The unit a column's name states by its suffix (``fz_front_n`` -> ``"N"``), or None."""
    low = name.lower()
    for suffix, unit in _SUFFIX_UNITS:
        if low.endswith(suffix) and len(low) > len(suffix):
            return unit
    return None


def normal_unit(unit: str) -> str:
    """A unit as :func:`column_unit` writes it (``"Nm"`` -> ``"N m"``); others unchanged."""
    return _ALIASES.get(unit.strip().lower(), unit.strip())


def check_unit(curve: SNCurve, column: str, source: str = "the S-N curve") -> None:
    """Refuse a curve whose stated unit is not the unit of load ``column``.

    Raises
    ------
    ConfigError
        Both units are known and differ; the message says what to change.
    """
    if curve.unit is None:
        return
    want = column_unit(column)
    have = normal_unit(curve.unit)
    if want is None or have == want:
        return
    a, b = _SCALE.get(have), _SCALE.get(want)
    if a is not None and b is not None and a[0] == b[0]:
        value = curve.amplitude_at_knee * a[1] / b[1]
        hint = (f"write amplitude_at_knee = {value:.6g} and unit = \"{want}\" "
                f"({curve.amplitude_at_knee:g} {have} = {value:.6g} {want})")
    else:
        hint = f"give a part whose curve is for this kind of load ({want})"
    raise ConfigError(
        f"{source} is in {have} but {column} is in {want}; {hint}")


@dataclass(frozen=True)
class Part:
    """A part: its name, where its data comes from, and its S-N curve.

    Attributes
    ----------
    name, source:
        Free text (empty if the file has none).
    load:
        The load column the curve is for, or None.
    sn_curve:
        The S-N curve.
    """

    name: str
    source: str
    load: str | None
    sn_curve: SNCurve


def _table(doc: dict[str, Any], key: str, where: str) -> dict[str, Any]:
    t = doc.get(key, {})
    if not isinstance(t, dict):
        raise ConfigError(f"{where}: [{key}] must be a table")
    return t


def parse_part(doc: dict[str, Any], where: str = "part file") -> Part:
    """A :class:`Part` from a parsed part file (``where`` names it in messages)."""
    unknown = sorted(set(doc) - {"part", "sn_curve"})
    if unknown:
        raise ConfigError(f"{where}: unknown table(s) {unknown}; a part file has [part] and "
                          "[sn_curve]")
    if "sn_curve" not in doc:
        raise ConfigError(f"{where}: no [sn_curve] table; it needs amplitude_at_knee, "
                          "cycles_at_knee and slope")
    sn = _table(doc, "sn_curve", where)
    part = _table(doc, "part", where)
    missing = [k for k in _SN_REQUIRED if k not in sn]
    if missing:
        raise ConfigError(f"{where}: [sn_curve] lacks {missing}; it needs amplitude_at_knee "
                          "(S_D, load unit), cycles_at_knee (N_D) and slope (k)")
    for table, keys, name in ((sn, _SN_KEYS, "sn_curve"), (part, _PART_KEYS, "part")):
        extra = sorted(set(table) - keys)
        if extra:
            raise ConfigError(f"{where}: unknown key(s) {extra} in [{name}]; known: "
                              f"{sorted(keys)}")
    unit = sn.get("unit")
    if unit is not None and (not isinstance(unit, str) or not unit.strip()):
        raise ConfigError(f"{where}: [sn_curve] unit must be a text such as \"N\", not {unit!r}")
    try:
        curve = SNCurve(
            amplitude_at_knee=sn["amplitude_at_knee"],
            cycles_at_knee=sn["cycles_at_knee"],
            slope=sn["slope"],
            slope_after_knee=sn.get("slope_after_knee"),
            mean_stress_sensitivity=sn.get("mean_stress_sensitivity", 0.0),
            unit=None if unit is None else normal_unit(unit),
        )
    except ConfigError as exc:
        raise ConfigError(f"{where}: [sn_curve] {exc}") from None
    load = part.get("load")
    for key in ("name", "source", "load"):
        if key in part and not isinstance(part[key], str):
            raise ConfigError(f"{where}: [part] {key} must be a text")
    return Part(str(part.get("name", "")), str(part.get("source", "")), load, curve)


def load_part(path: str | Path) -> Part:
    """Read a part file (TOML, see the module docstring).

    Raises
    ------
    InputError
        The file is missing or not TOML.
    ConfigError
        Missing or unknown keys, a negative or zero slope or knee, ...
    """
    p = Path(path)
    return parse_part(read_toml(p, _PART_FILE), str(p))


_PART_FILE = FileErrors(InputError, "part file", invalid_message="not a TOML file")


def ride_distance_m(t_s: np.ndarray, speed_mps: np.ndarray) -> float:
    """Distance ridden, m: the trapezoidal integral of ``speed_mps`` over ``t_s``.

    Raises
    ------
    InputError
        NaN or negative speeds, or times that do not increase.
    """
    t = np.asarray(t_s, dtype=np.float64)
    v = np.asarray(speed_mps, dtype=np.float64)
    if len(t) < 2:
        raise InputError("the ride's distance needs at least two samples of t_s and speed_mps")
    if not (np.isfinite(t).all() and np.isfinite(v).all()):
        raise InputError("t_s or speed_mps has empty or NaN cells; the ride's distance is "
                         "unknown (fill them, or give --target-h instead)")
    if not (np.diff(t) > 0).all():
        raise InputError("t_s must increase from row to row to integrate speed_mps")
    if (v < 0).any():
        raise InputError("speed_mps has negative values; the ride's distance is unknown")
    return float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(t)))


def ride_duration_s(t_s: np.ndarray) -> float:
    """Duration of a ride, s: last minus first ``t_s`` (InputError if not increasing)."""
    t = np.asarray(t_s, dtype=np.float64)
    if len(t) < 2 or not np.isfinite(t).all() or not (np.diff(t) > 0).all():
        raise InputError("t_s must be finite and increase from row to row to know the "
                         "ride's duration")
    return float(t[-1] - t[0])


@dataclass(frozen=True)
class Life:
    """Damage extrapolated to a target and the life where it reaches 1.

    ``ride``, ``target`` and ``life`` share one unit (km or h).

    Attributes
    ----------
    ride:
        Length of the ride the damage was counted on.
    target:
        Target length (design life) to extrapolate to.
    damage_at_target:
        ``D target / ride``.
    life:
        ``ride / D``; inf without damage.
    """

    ride: float
    target: float
    damage_at_target: float
    life: float


def extrapolate_life(damage: float, ride: float, target: float) -> Life:
    """Extrapolate ``damage`` counted on ``ride`` to ``target`` (same unit, both > 0)."""
    d, r, t = float(damage), float(ride), float(target)
    if not math.isfinite(d) or d < 0:
        raise ConfigError(f"damage must be finite and >= 0, not {damage!r}")
    if not math.isfinite(r) or r <= 0:
        raise InputError(f"the ride must have a length > 0 to extrapolate from, not {ride!r}")
    if not math.isfinite(t) or t <= 0:
        raise ConfigError(f"the target must be finite and > 0, not {target!r}")
    return Life(r, t, d * t / r, r / d if d > 0 else math.inf)

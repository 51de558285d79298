"""Rider types for speed profiles (thesis Section 4.2.4, Table 4.5) and custom riders from TOML.

A rider has a lateral acceleration threshold ``g_th`` (in g), which sets
the curve speed ``v_max,c = sqrt(g_th g / c)`` (Eq. 4.12), a maximum speed
``v(r)`` per road class, and the radius of its gg circle (Eq. 4.13), in g,
which bounds the combined longitudinal and lateral acceleration
``sqrt(a_lon^2 + a_lat^2) <= friction_g g``. The thesis draws the circle
with the rider's threshold, so ``friction_g`` defaults to ``lateral_g``;
``friction_g`` may not exceed ``mu = 1`` (Eq. 4.13). Optional ``accel_g`` and
``brake_g`` cap the longitudinal acceleration and deceleration further
(default: the circle alone, as in the thesis).

Built-in riders: beginner, advanced and expert of thesis Table 4.5, whose
numbers are :data:`onboard.rider_types.TABLE_4_5` (the one copy, shared with
the fleet's population personas). The table ends at E, so F, G and H take the
speed of E.

Rider file (TOML), every key in SI or g as its name says::

    [rider]
    name = "sporty"          # letters, digits, '-' and '_' (it names files)
    lateral_g = 0.8          # g_th
    friction_g = 0.9         # optional, default lateral_g, at most 1
    accel_g = 0.5            # optional
    brake_g = 0.8            # optional
    [rider.speed_mps]        # A is required; a missing class takes the
    A = 55.0                 # speed of the next smoother class given
    B = 42.0
    C = 25.0

Imports the standard library, :mod:`onboard.constants`, :mod:`onboard.iso8608`,
:mod:`onboard.rider_types` and :mod:`replay.errors`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from onboard.constants import G_MPS2
from onboard.fileio import FileErrors, read_toml
from onboard.iso8608 import CLASSES
from onboard.rider_types import TABLE_4_5, RiderType
from replay.errors import RiderError

__all__ = [
    "BUILTIN_RIDERS",
    "G_MPS2",
    "MU",
    "Rider",
    "builtin_rider",
    "load_rider",
    "parse_rider",
    "resolve_rider",
    "rider_to_json",
]

#: Friction coefficient of the gg circle, thesis Eq. 4.13.
MU = 1.0
#: Highest speed a rider file may give, m/s (360 km/h).
_MAX_SPEED_MPS = 100.0
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$")
_KEYS = {"name", "lateral_g", "friction_g", "accel_g", "brake_g", "speed_mps"}


@dataclass(frozen=True)
class Rider:
    """A rider type (see the module docstring).

    Attributes
    ----------
    name:
        Short name, used in file names (``speed-<name>.csv``).
    lateral_g:
        ``g_th`` in g: the curve-speed threshold of Eq. 4.12.
    speed_mps:
        ``v(r)`` in m/s for classes A..H (8 values).
    friction_g:
        Radius of the gg circle in g (Eq. 4.13); ``None`` means ``lateral_g``.
    accel_g, brake_g:
        Optional caps of the longitudinal acceleration / deceleration in g.
    source:
        Where the numbers come from.
    """

    name: str
    lateral_g: float
    speed_mps: tuple[float, ...]
    friction_g: float | None = None
    accel_g: float | None = None
    brake_g: float | None = None
    source: str = ""

    def __post_init__(self) -> None:
        where = f"rider {self.name!r}"
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise RiderError(f"rider name {self.name!r} must be 1-64 letters, digits, '-' or "
                             "'_' (it becomes part of file names)")
        for key in ("lateral_g", "friction_g", "accel_g", "brake_g"):
            value = getattr(self, key)
            if value is None and key != "lateral_g":
                continue
            if isinstance(value, bool) or not isinstance(value, int | float) or not (
                    math.isfinite(value) and value > 0):
                raise RiderError(f"{where}: {key} must be a positive number of g, got {value!r}")
        if self.friction_used_g > MU:
            raise RiderError(f"{where}: friction_g = {self.friction_used_g} exceeds mu = {MU} "
                             "(thesis Eq. 4.13): no tyre on a road gives that")
        if self.lateral_g > self.friction_used_g:
            raise RiderError(f"{where}: lateral_g = {self.lateral_g} exceeds the gg circle "
                             f"friction_g = {self.friction_used_g}: set friction_g >= lateral_g")
        for key in ("accel_g", "brake_g"):
            value = getattr(self, key)
            if value is not None and value > self.friction_used_g:
                raise RiderError(f"{where}: {key} = {value} exceeds the gg circle friction_g = "
                                 f"{self.friction_used_g}")
        if len(self.speed_mps) != len(CLASSES):
            raise RiderError(f"{where}: needs a speed for each of the classes A..H")
        for cls, v in zip(CLASSES, self.speed_mps, strict=True):
            if isinstance(v, bool) or not isinstance(v, int | float) or not (
                    math.isfinite(v) and 0 < v <= _MAX_SPEED_MPS):
                raise RiderError(f"{where}: speed for class {cls} must be in (0, "
                                 f"{_MAX_SPEED_MPS:g}] m/s, got {v!r}")

    @property
    def friction_used_g(self) -> float:
        """Radius of the gg circle in g (``friction_g``, else ``lateral_g``)."""
        return self.lateral_g if self.friction_g is None else self.friction_g

    @property
    def lateral_mps2(self) -> float:
        """``g_th`` in m/s^2."""
        return self.lateral_g * G_MPS2

    @property
    def friction_mps2(self) -> float:
        """Radius of the gg circle in m/s^2."""
        return self.friction_used_g * G_MPS2

    @property
    def accel_mps2(self) -> float:
        """Longitudinal acceleration cap in m/s^2 (the circle's radius without a cap)."""
        return (self.friction_used_g if self.accel_g is None else self.accel_g) * G_MPS2

    @property
    def brake_mps2(self) -> float:
        """Longitudinal deceleration cap in m/s^2 (the circle's radius without a cap)."""
        return (self.friction_used_g if self.brake_g is None else self.brake_g) * G_MPS2


def _table(row: RiderType) -> Rider:
    speeds = row.max_speed_mps
    full = speeds + (speeds[-1],) * (len(CLASSES) - len(speeds))
    return Rider(row.name, row.lateral_g, full,
                 source="thesis Table 4.5 (F-H take the speed of E)")


#: Thesis Table 4.5 (the numbers: :data:`onboard.rider_types.TABLE_4_5`).
BUILTIN_RIDERS: dict[str, Rider] = {name: _table(row) for name, row in TABLE_4_5.items()}


def builtin_rider(name: str) -> Rider:
    """A rider of Table 4.5 by name (beginner, advanced, expert)."""
    try:
        return BUILTIN_RIDERS[name.strip().lower()]
    except KeyError:
        raise RiderError(f"unknown rider {name!r}: use one of {', '.join(BUILTIN_RIDERS)} or "
                         "a rider TOML file") from None


def parse_rider(doc: Any, where: str = "rider file") -> Rider:
    """A :class:`Rider` from the parsed TOML document (see the module docstring)."""
    table = doc.get("rider") if isinstance(doc, dict) else None
    if not isinstance(table, dict):
        raise RiderError(f"{where}: needs a [rider] table")
    unknown = sorted(set(table) - _KEYS)
    if unknown:
        raise RiderError(f"{where}: unknown keys {unknown} in [rider]; allowed: {sorted(_KEYS)}")
    for key in ("name", "lateral_g", "speed_mps"):
        if key not in table:
            raise RiderError(f"{where}: [rider] needs {key!r}")
    speeds = table["speed_mps"]
    if not isinstance(speeds, dict):
        raise RiderError(f"{where}: [rider.speed_mps] must be a table of class = speed")
    bad = sorted(k for k in speeds if k.upper() not in CLASSES)
    if bad:
        raise RiderError(f"{where}: unknown road classes {bad} in [rider.speed_mps]; use A..H")
    given = {k.upper(): v for k, v in speeds.items()}
    if "A" not in given:
        raise RiderError(f"{where}: [rider.speed_mps] needs at least class A")
    full: list[float] = []
    for cls in CLASSES:
        full.append(given.get(cls, full[-1] if full else math.nan))
    return Rider(name=table["name"], lateral_g=table["lateral_g"], speed_mps=tuple(full),
                 friction_g=table.get("friction_g"), accel_g=table.get("accel_g"),
                 brake_g=table.get("brake_g"), source=where)


_RIDER_FILE = FileErrors(RiderError, what="rider file",
                         hint="write one with 'motoprofile onboard rider-profile' or name a "
                              "built-in rider (beginner, advanced, expert)",
                         unreadable="cannot read rider file", invalid_message="not valid TOML")


def load_rider(path: str | Path) -> Rider:
    """Read a rider TOML file; :class:`RiderError` says what is wrong."""
    doc = read_toml(path, _RIDER_FILE)
    return parse_rider(doc, str(path))


def resolve_rider(text: str) -> Rider:
    """A built-in rider by name, or a rider file by path (anything with a '.' or '/')."""
    if text.strip().lower() in BUILTIN_RIDERS:
        return builtin_rider(text)
    if "/" in text or "." in text or Path(text).exists():
        return load_rider(text)
    return builtin_rider(text)


def rider_to_json(rider: Rider) -> dict[str, Any]:
    """The rider's numbers as JSON (``friction_g`` etc. resolved)."""
    return {
        "name": rider.name,
        "lateral_g": rider.lateral_g,
        "friction_g": rider.friction_used_g,
        "accel_g": rider.accel_mps2 / G_MPS2,
        "brake_g": rider.brake_mps2 / G_MPS2,
        "speed_mps": dict(zip(CLASSES, rider.speed_mps, strict=True)),
        "source": rider.source,
    }

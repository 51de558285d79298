"""One cell of a damage matrix: its settings, its result, each kind's loads and what a kind is.

The part of the matrix machinery that the kinds build on, below them:
:mod:`replay.loads.lateral` and :mod:`replay.loads.longitudinal` describe
their kind as a :class:`KindSpec` and simulate their cells into a
:class:`CellResult` with :func:`manoeuvre_cell` on a road of
:func:`manoeuvre_road_m`; :mod:`replay.loads.kinds` (the registry of kinds)
imports them, and :mod:`replay.loads.matrix` (which builds every kind and
re-exports the names here) imports the registry. So no module of a kind
imports the registry or the matrix module, and the order is
``cell <- lateral, longitudinal <- kinds <- matrix``.

The loads of every kind are here, not in the kind modules, because
:class:`MatrixSettings` checks its limits against all of them.

Imports numpy, :mod:`onboard`, :mod:`replay.loads.model` (for its error) and
:mod:`replay.road` (the ISO 8608 road under a manoeuvre).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from onboard.damage_matrix import KINDS
from onboard.durability import damage
from onboard.iso8608 import class_index as iso_class_index
from onboard.iso8608 import gd_n0_m3
from replay.loads.model import LoadModelError
from replay.road import fft_road_m

__all__ = [
    "LATERAL_LOADS",
    "LOADS",
    "LONGITUDINAL_LOADS",
    "CellResult",
    "KindSpec",
    "MatrixSettings",
    "loads_of",
    "manoeuvre_cell",
    "manoeuvre_road_m",
]

#: Loads of the vertical matrices: the built-in model on a straight road at constant speed.
LOADS: tuple[str, ...] = ("fz_front_n", "fz_rear_n", "fs_front_n", "fs_rear_n")
#: Loads of the lateral matrices and the load-time-function column each is taken from.
LATERAL_LOADS: dict[str, str] = {
    "fy_front_n": "fy_front_n", "fy_rear_n": "fy_rear_n",
    "fz_front_n_lateral": "fz_front_n", "fz_rear_n_lateral": "fz_rear_n",
    "fs_front_n_lateral": "fs_front_n", "fs_rear_n_lateral": "fs_rear_n",
}
#: Loads of the longitudinal matrices and the load-time-function column of each.
LONGITUDINAL_LOADS: dict[str, str] = {
    "fx_front_n": "fx_front_n", "fx_rear_n": "fx_rear_n",
    "fz_front_n_longitudinal": "fz_front_n", "fz_rear_n_longitudinal": "fz_rear_n",
    "fs_front_n_longitudinal": "fs_front_n", "fs_rear_n_longitudinal": "fs_rear_n",
}


@dataclass(frozen=True)
class MatrixSettings:
    """How the cells are simulated and reduced."""

    length_m: float = 200.0
    seeds: int = 5
    beta: float = 5.0
    window_s: float = 1.0
    run_in_s: float = 2.0
    ds_m: float = 0.05
    service_factor: float | None = None
    max_lift_off_share: float = 1.0
    service_limits_n: Mapping[str, float] = field(default_factory=dict)
    misuse_limits_n: Mapping[str, float] = field(default_factory=dict)
    special_damage_ratio: float | None = None
    #: ISO 8608 class of the road under the lateral and longitudinal manoeuvres
    #: ("A".."H"), or None for a smooth road (no roughness at all).
    road_class: str | None = "A"

    def __post_init__(self) -> None:
        if self.length_m <= 0 or self.seeds < 1 or self.window_s <= 0 or self.ds_m <= 0:
            raise LoadModelError("length_m, seeds, window_s and ds_m must be positive")
        if not 0 <= self.max_lift_off_share <= 1:
            raise LoadModelError("max_lift_off_share must be between 0 and 1")
        if self.service_factor is not None and self.service_factor <= 1:
            raise LoadModelError("service_factor must exceed 1 (it multiplies the static load)")
        if self.special_damage_ratio is not None and not self.special_damage_ratio > 0:
            raise LoadModelError("special_damage_ratio must be > 0 (a multiple of the damage "
                                 "of class B at 10 m/s)")
        if self.road_class is not None:
            try:
                iso_class_index(self.road_class)
            except Exception:
                raise LoadModelError(f"road_class must be one of A..H or None (a smooth "
                                     f"road), got {self.road_class!r}") from None
        every = [name for kind in KINDS for name in loads_of(kind)]
        for name in ("service_limits_n", "misuse_limits_n"):
            limits = getattr(self, name)
            unknown = set(limits) - set(every)
            if unknown:
                raise LoadModelError(f"{name.removesuffix('_n').replace('_', ' ')} for "
                                     f"unknown loads {sorted(unknown)}; the model gives "
                                     f"{every}")
            if any(not (isinstance(x, int | float) and x > 0) for x in limits.values()):
                raise LoadModelError(f"{name}: limits must be positive forces in N")

    def key_fields(self, kind: str = "vertical") -> dict[str, Any]:
        """What changes a cell's result of ``kind`` (for the cache key)."""
        d = asdict(self)
        for name in ("seeds", "service_factor", "service_limits_n", "max_lift_off_share",
                     "misuse_limits_n", "special_damage_ratio"):
            d.pop(name)
        if kind == "vertical":
            d.pop("road_class")  # a vertical cell's class is the cell: keys as before
        else:
            for name in ("length_m", "window_s"):  # the manoeuvre sets them
                d.pop(name)
        return d


def loads_of(kind: str) -> tuple[str, ...]:
    """The matrix loads of ``kind`` (``vertical``, ``lateral``, ``longitudinal``)."""
    if kind == "vertical":
        return LOADS
    if kind == "lateral":
        return tuple(LATERAL_LOADS)
    if kind == "longitudinal":
        return tuple(LONGITUDINAL_LOADS)
    raise ValueError(f"no kind spec for {kind!r}")


@dataclass(frozen=True)
class CellResult:
    """One cell and seed: per-window damage and maximum of each load."""

    class_index: int
    speed_mps: float
    seed: int
    damage_per_window: dict[str, list[float]]
    max_load_n: dict[str, float]
    lift_off_share: float = 0.0


def manoeuvre_road_m(settings: MatrixSettings, n: int, seed: int, row: int, speed_mps: float,
                     salt: int) -> np.ndarray:
    """Elevation (m) of ``n`` samples every ``settings.ds_m`` under a lateral or longitudinal
    cell's manoeuvre: ISO 8608 class ``settings.road_class`` (zeros for a smooth road), its
    seed from the cell, the road seed and the kind's ``salt``."""
    if settings.road_class is None:
        return np.zeros(n)
    road_seed = seed * 1000 + row * 37 + round(speed_mps) + salt
    return fft_road_m(n, settings.ds_m, gd_n0_m3(iso_class_index(settings.road_class)),
                      seed=road_seed)


def manoeuvre_cell(columns: Mapping[str, np.ndarray], lift_off_s: float, fs_hz: float,
                   loads: Mapping[str, str], window: np.ndarray, after: np.ndarray, row: int,
                   speed_mps: float, seed: int, settings: MatrixSettings,
                   per_second: bool = False) -> CellResult:
    """A lateral or longitudinal cell's result from its ride's load columns: per matrix load
    (``loads`` maps it to its column) the damage over the samples of ``window`` (the
    manoeuvre; ``per_second``: of each whole second of it) and the largest value over
    ``after`` (the manoeuvre's start to the ride's end); the share of ``after`` with a
    tyre off the road."""
    per = round(fs_hz)
    out_d: dict[str, list[float]] = {}
    out_max: dict[str, float] = {}
    for load, column in loads.items():
        x = columns[column]
        if per_second:
            w = x[window]
            out_d[load] = [damage(w[k * per:(k + 1) * per], beta=settings.beta).damage
                           for k in range(w.size // per)]
        else:
            out_d[load] = [damage(x[window], beta=settings.beta).damage]
        out_max[load] = float(np.max(np.abs(x[after])))
    lift = lift_off_s / max(float(np.sum(after)) / fs_hz, 1e-9)
    return CellResult(row, float(speed_mps), seed, out_d, out_max, min(lift, 1.0))


@dataclass(frozen=True, eq=False)
class KindSpec:
    """What a kind of matrix is made of (see the module docstring).

    ``loads`` maps each matrix load to its load-time-function column;
    ``valid`` is the rows x 12 mask of the cells that get a value;
    ``simulate(model, row, speed_mps, seed, settings)`` gives a
    :class:`CellResult` whose ``damage_per_window``
    holds the damage of the whole manoeuvre (one value per seed);
    ``counted_seconds(model, row, speed_mps)`` the seconds the onboard unit
    counts for it, the divisor that makes the cell a damage per second.
    """

    kind: str
    rows: tuple[float, ...]
    row_unit: str
    loads: dict[str, str]
    valid: np.ndarray
    reference_cell: tuple[int, float]
    version: int
    manoeuvre: str
    simulate: Callable[..., Any]
    counted_seconds: Callable[..., float]

    def row_label(self, row: int) -> str:
        """A row for messages, e.g. ``0.0245 1/m`` or ``-4.9 m/s^2``."""
        return f"{self.rows[row]:.4g} {self.row_unit}"

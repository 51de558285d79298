"""Population personas: distributions of how a customer type rides, read from TOML.

A persona (thesis Section 5.5: commuters, tourers, ...) describes a customer
type by distributions between customers, not by ride legs (the demo's
``motoprofile/data/personas.toml`` is a different description). The shipped
set is ``fleet/data/personas.toml``; a user's file of the same shape replaces
it. Every key, per persona ``[persona.NAME]``:

``description`` (text, optional) and ``share`` (> 0; the shares of all
personas add up to 1): the persona's part of the population.

``[persona.NAME.distance]`` ``median_km`` (> 0) and ``sigma`` (>= 0): yearly
distance, lognormal with that median and standard deviation of ln(distance);
``sigma = 0`` gives every customer ``median_km``.

``[persona.NAME.classes]`` ``share`` (a table ``{A = 0.4, B = 0.5, ...}``:
mean share of the distance on each ISO 8608 class; missing classes are 0;
the values add up to 1) and ``concentration`` (optional, > 0): the Dirichlet
concentration alpha_0 of the scatter between customers (a customer's shares
are Dirichlet(alpha_0 * share)); absent or ``inf`` = every customer has the
mean shares.

``[persona.NAME.speed]`` one table per class with a positive share,
``A = { mean_mps = 27, sd_mps = 6 }``: the per-second mean speed on that
class, normal in m/s (``sd_mps = 0``: always ``mean_mps``; ``mean_mps >=
2.5``, as slower is standstill); and ``pace_sigma`` (optional, >= 0): each
customer's speeds are multiplied by a lognormal factor with that standard
deviation of its logarithm (median 1); absent or 0 = no pace scatter.

``rider`` (optional; thesis Table 4.5) either names a rider type of the
table, ``rider = "beginner"`` (``advanced``, ``expert``: its g_th and v(r)
for A..E from :data:`onboard.rider_types.TABLE_4_5`, the one copy of those
numbers; F..H, which the table leaves out, have no cap), or is a table
``[persona.NAME.rider]`` with ``lateral_g`` (g_th in g, 0 < g_th <= 1.5,
default 1) and ``max_speed_mps`` (``{A = 36, ...}``, the rider's v(r) per
class in m/s, >= 2.5; a class without one has no cap).

``[persona.NAME.curves]`` (optional; absent = no curves) ``time_share`` (0..1,
the part of the riding time spent in curves), ``concentration`` (optional,
> 0: Beta scatter of the time share between customers, Beta(kappa m,
kappa (1 - m)); absent or ``inf`` = none), ``median_curvature_1pm`` (> 0) and
``sigma`` (>= 0): the curvature of the curve seconds, lognormal in 1/m.

A top-level ``schema = "motoprofile.population-personas/1"`` is optional; any
other value, an unknown key or a bad value raises
:class:`fleet.errors.FleetConfigError` naming the file and the key.

Imports the standard library, :mod:`fleet.errors`, :mod:`onboard.histograms` and
:mod:`onboard.rider_types`.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from fleet.errors import FleetConfigError
from onboard.fileio import FileErrors, read_toml
from onboard.histograms import ROAD_CLASSES, STANDSTILL_MPS
from onboard.rider_types import TABLE_4_5

__all__ = [
    "DEFAULT_PERSONAS",
    "SCHEMA",
    "Persona",
    "PersonaSet",
    "load_personas",
    "parse_personas",
]

SCHEMA = "motoprofile.population-personas/1"
DEFAULT_PERSONAS = "fleet/data/personas.toml"
"""Where the shipped set lives (package data of :mod:`fleet`)."""
MAX_LATERAL_G = 1.5
_SHARE_TOL = 1e-6
_N = len(ROAD_CLASSES)


@dataclass(frozen=True)
class Persona:
    """One customer type (see the module docstring for the meaning of every field).

    Per-class tuples run A..H. ``speed_mean_mps`` is NaN for a class without
    a speed table (its share is 0); ``max_speed_mps`` is ``inf`` where the
    rider has no cap. ``class_concentration`` and ``curve_concentration`` are
    None for no scatter.
    """

    name: str
    description: str
    share: float
    median_km: float
    distance_sigma: float
    class_share: tuple[float, ...]
    class_concentration: float | None
    speed_mean_mps: tuple[float, ...]
    speed_sd_mps: tuple[float, ...]
    pace_sigma: float
    lateral_g: float
    max_speed_mps: tuple[float, ...]
    curve_time_share: float
    curve_concentration: float | None
    median_curvature_1pm: float
    curvature_sigma: float


@dataclass(frozen=True)
class PersonaSet:
    """The personas of one file, in file order; ``source`` names the file."""

    personas: tuple[Persona, ...]
    source: str

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.personas)


class _Table:
    """A TOML table being read: every key must be taken, leftovers are unknown keys."""

    def __init__(self, source: str, where: str, value: Any) -> None:
        if not isinstance(value, Mapping):
            raise _error(source, where, f"must be a table, got {value!r}")
        self.source, self.where, self.items = source, where, dict(value)

    def key(self, name: str) -> str:
        return f"{self.where}.{name}" if self.where else name

    def number(self, name: str, default: float | None = None, *, low: float = -math.inf,
               high: float = math.inf, low_open: bool = False, allow_inf: bool = False,
               what: str = "") -> float:
        if name not in self.items:
            if default is None:
                raise _error(self.source, self.key(name), f"missing ({what})")
            return default
        x = self.items.pop(name)
        ok = isinstance(x, int | float) and not isinstance(x, bool) and not math.isnan(x)
        ok = ok and (math.isfinite(x) or (allow_inf and x == math.inf))
        ok = ok and (x > low if low_open else x >= low) and x <= high
        if not ok:
            rng = f"{'>' if low_open else '>='} {low:g}" + (f" and <= {high:g}"
                                                            if high < math.inf else "")
            raise _error(self.source, self.key(name), f"must be a number {rng} ({what}), "
                         f"got {x!r}")
        return float(x)

    def table(self, name: str) -> _Table:
        if name not in self.items:
            raise _error(self.source, self.key(name), "missing table")
        return _Table(self.source, self.key(name), self.items.pop(name))

    def optional_table(self, name: str) -> _Table | None:
        return self.table(name) if name in self.items else None

    def text(self, name: str) -> str:
        x = self.items.pop(name, "")
        if not isinstance(x, str):
            raise _error(self.source, self.key(name), f"must be a string, got {x!r}")
        return x

    def only(self, *allowed: str) -> None:
        """Reject unknown keys first, so that a misspelt key is named as such."""
        for k in self.items:
            if k not in allowed:
                raise _error(self.source, self.key(k),
                             f"unknown key (allowed here: {', '.join(allowed)})")


def _error(source: str, key: str, message: str) -> FleetConfigError:
    return FleetConfigError(f"{source}: {key}: {message}")


def _per_class(t: _Table, what: str, *, low: float, low_open: bool = False) -> dict[int, float]:
    out = {}
    for k in list(t.items):
        if k not in ROAD_CLASSES:
            raise _error(t.source, t.key(k), f"unknown key: expected ISO 8608 classes "
                         f"{', '.join(ROAD_CLASSES)}")
        out[ROAD_CLASSES.index(k)] = t.number(k, low=low, low_open=low_open, what=what)
    return out


def _concentration(t: _Table) -> float | None:
    c = t.number("concentration", math.inf, low=0.0, low_open=True, allow_inf=True,
                 what="scatter between customers; inf or absent = none")
    return None if math.isinf(c) else c


def _table_4_5_rider(source: str, key: str, name: str) -> tuple[float, dict[int, float]]:
    """``g_th`` and the v(r) caps by class index of the Table 4.5 rider ``name``."""
    row = TABLE_4_5.get(name.strip().lower())
    if row is None:
        raise _error(source, key, f"unknown rider {name!r}: use one of "
                     f"{', '.join(TABLE_4_5)} (thesis Table 4.5) or a table "
                     "{ lateral_g = ..., max_speed_mps = { A = ..., ... } }")
    return row.lateral_g, {ROAD_CLASSES.index(k): v for k, v in row.speed_by_class_mps().items()}


def _persona(source: str, name: str, value: Any) -> Persona:
    t = _Table(source, f"persona.{name}", value)
    t.only("description", "share", "distance", "classes", "speed", "rider", "curves")
    description = t.text("description")
    share = t.number("share", low=0.0, low_open=True, high=1.0, what="part of the population")

    d = t.table("distance")
    d.only("median_km", "sigma")
    median_km = d.number("median_km", low=0.0, low_open=True, what="median yearly km")
    distance_sigma = d.number("sigma", low=0.0, high=5.0, what="sd of ln(yearly km)")

    c = t.table("classes")
    c.only("share", "concentration")
    share_t = c.table("share")
    shares = _per_class(share_t, "share of the distance", low=0.0)
    total = sum(shares.values())
    if abs(total - 1.0) > _SHARE_TOL:
        raise _error(source, share_t.where, f"the class shares add up to {total:g}; "
                     "make them add up to 1")
    class_share = tuple(shares.get(i, 0.0) for i in range(_N))
    class_concentration = _concentration(c)

    s = t.table("speed")
    s.only("pace_sigma", *ROAD_CLASSES)
    pace_sigma = s.number("pace_sigma", 0.0, low=0.0, high=2.0,
                          what="sd of ln(the customer's speed factor)")
    mean = [math.nan] * _N
    sd = [math.nan] * _N
    for k in list(s.items):
        ct = s.table(k)
        ct.only("mean_mps", "sd_mps")
        i = ROAD_CLASSES.index(k)
        mean[i] = ct.number("mean_mps", low=STANDSTILL_MPS, high=100.0,
                            what="mean speed in m/s; slower is standstill")
        sd[i] = ct.number("sd_mps", low=0.0, high=100.0, what="speed sd in m/s")
    missing = [ROAD_CLASSES[i] for i in range(_N) if class_share[i] > 0 and math.isnan(mean[i])]
    if missing:
        raise _error(source, s.where, f"no speed for class(es) {', '.join(missing)}, which have "
                     f"a share; add e.g. {missing[0]} = {{ mean_mps = 20, sd_mps = 4 }}")

    lateral_g, caps = 1.0, dict[int, float]()
    if isinstance(t.items.get("rider"), str):
        lateral_g, caps = _table_4_5_rider(source, t.key("rider"), t.items.pop("rider"))
    elif (r := t.optional_table("rider")) is not None:
        r.only("lateral_g", "max_speed_mps")
        lateral_g = r.number("lateral_g", 1.0, low=0.0, low_open=True, high=MAX_LATERAL_G,
                             what="g_th in g, thesis Table 4.5")
        cap_t = r.optional_table("max_speed_mps")
        if cap_t is not None:
            caps = _per_class(cap_t, "v(r) in m/s, thesis Table 4.5", low=STANDSTILL_MPS)

    cv = t.optional_table("curves")
    curve_share, curve_conc, med_c, sig_c = 0.0, None, 0.01, 0.0
    if cv is not None:
        cv.only("time_share", "concentration", "median_curvature_1pm", "sigma")
        curve_share = cv.number("time_share", low=0.0, high=1.0,
                                what="part of the riding time in curves")
        curve_conc = _concentration(cv)
        med_c = cv.number("median_curvature_1pm", low=0.0, low_open=True, high=10.0,
                          what="median curvature in 1/m")
        sig_c = cv.number("sigma", low=0.0, high=5.0, what="sd of ln(curvature)")
    return Persona(
        name=name, description=description, share=share, median_km=median_km,
        distance_sigma=distance_sigma, class_share=class_share,
        class_concentration=class_concentration, speed_mean_mps=tuple(mean),
        speed_sd_mps=tuple(sd), pace_sigma=pace_sigma, lateral_g=lateral_g,
        max_speed_mps=tuple(caps.get(i, math.inf) for i in range(_N)),
        curve_time_share=curve_share, curve_concentration=curve_conc,
        median_curvature_1pm=med_c, curvature_sigma=sig_c)


def parse_personas(doc: Mapping[str, Any], source: str = "personas") -> PersonaSet:
    """The personas of a parsed TOML document (``source`` names it in errors)."""
    top = _Table(source, "", doc)
    top.only("schema", "persona")
    schema = top.items.pop("schema", SCHEMA)
    if schema != SCHEMA:
        raise _error(source, "schema", f"{schema!r} is not supported: this motoprofile reads "
                     f"{SCHEMA!r}")
    table = top.optional_table("persona")
    if table is None or not table.items:
        raise _error(source, "persona", "no [persona.NAME] tables")
    personas = tuple(_persona(source, str(k), v) for k, v in table.items.items())
    total = sum(p.share for p in personas)
    if abs(total - 1.0) > _SHARE_TOL:
        raise _error(source, "persona.*.share", f"the persona shares add up to {total:g}; "
                     "make them add up to 1")
    return PersonaSet(personas, source)


_PERSONAS_FILE = FileErrors(FleetConfigError, what="personas file",
                            invalid_message="not valid TOML")


def load_personas(path: str | Path | None = None) -> PersonaSet:
    """Read and check a personas file (default: the shipped ``fleet/data/personas.toml``)."""
    if path is None:
        text = resources.files("fleet").joinpath("data/personas.toml").read_text("utf-8")
        source = DEFAULT_PERSONAS
    else:
        return parse_personas(read_toml(path, _PERSONAS_FILE), str(path))
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:  # the shipped file: a broken install
        raise FleetConfigError(f"{source}: not valid TOML ({exc})") from None
    return parse_personas(doc, source)

"""Customer personas: who rides where, how fast, how curvy (the demo's population).

A persona is a weighted list of leg templates (road class, speed range,
length range, curve radius); a customer's ride is drawn from it with a seed.
The shipped set is ``motoprofile/data/personas.toml``; a user's file of the
same shape can replace it.

Imports :mod:`onboard`.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from onboard.errors import ConfigError
from onboard.fileio import FileErrors, read_toml
from onboard.iso8608 import class_index
from onboard.simulation.ride import Leg

__all__ = ["LegTemplate", "Persona", "draw_legs", "load_personas"]


@dataclass(frozen=True)
class LegTemplate:
    """One kind of leg a persona rides."""

    road_class: str
    speed_mps: tuple[float, float]
    length_m: tuple[float, float]
    curve_radius_m: float
    weight: float


@dataclass(frozen=True)
class Persona:
    """A customer type."""

    name: str
    description: str
    share: float
    rider: str
    legs: tuple[LegTemplate, ...]


def _pair(value: object, what: str) -> tuple[float, float]:
    if isinstance(value, int | float):
        return float(value), float(value)
    if isinstance(value, list) and len(value) == 2 and all(isinstance(x, int | float)
                                                            for x in value):
        lo, hi = float(value[0]), float(value[1])
        if 0 < lo <= hi:
            return lo, hi
    raise ConfigError(f"{what}: expected a positive number or [low, high], got {value!r}")


_PERSONAS_FILE = FileErrors(ConfigError, what="personas file", invalid_message="not valid TOML")


def load_personas(path: str | Path | None = None) -> tuple[Persona, ...]:
    """The personas of a TOML file (default: the shipped set)."""
    if path is None:
        text = resources.files("motoprofile").joinpath("data/personas.toml").read_text("utf-8")
        source = "personas.toml"
        try:
            doc = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:  # the shipped file: a broken install
            raise ConfigError(f"{source}: not valid TOML ({exc})") from None
    else:
        source = str(path)
        doc = read_toml(path, _PERSONAS_FILE)
    table = doc.get("persona", {})
    out = []
    for name, p in table.items():
        where = f"{source}: persona {name}"
        try:
            legs = tuple(LegTemplate(
                road_class="ABCDEFGH"[class_index(str(leg["road_class"]))],
                speed_mps=_pair(leg["speed_mps"], f"{where} speed_mps"),
                length_m=_pair(leg["length_m"], f"{where} length_m"),
                curve_radius_m=float(leg.get("curve_radius_m", 0.0)),
                weight=float(leg.get("weight", 1.0))) for leg in p["legs"])
            out.append(Persona(name, str(p.get("description", "")), float(p["share"]),
                               str(p.get("rider", "advanced")), legs))
        except (KeyError, TypeError) as exc:
            raise ConfigError(f"{where}: missing or malformed key {exc}") from None
    if not out:
        raise ConfigError(f"{source}: no [persona.NAME] tables")
    if any(p.share <= 0 for p in out) or any(leg.weight <= 0 for p in out for leg in p.legs):
        raise ConfigError(f"{source}: shares and weights must be positive")
    return tuple(out)


def draw_legs(persona: Persona, rng: np.random.Generator, duration_s: float) -> list[Leg]:
    """Legs for about ``duration_s`` of riding, drawn from the persona's templates."""
    weights = np.array([leg.weight for leg in persona.legs])
    weights = weights / weights.sum()
    legs: list[Leg] = []
    t = 0.0
    while t < duration_s:
        tpl = persona.legs[int(rng.choice(len(persona.legs), p=weights))]
        speed = float(rng.uniform(*tpl.speed_mps))
        length = float(rng.uniform(*tpl.length_m))
        radius = tpl.curve_radius_m if tpl.curve_radius_m > 0 else None
        legs.append(Leg(length, tpl.road_class, speed, radius))
        t += length / speed
    return legs

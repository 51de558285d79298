"""DBC files and signal maps: which CAN signal carries which canonical quantity.

:func:`load_dbc` reads a DBC with cantools. :func:`load_signal_map` reads a
signal map (TOML, docs/architecture.md §4.4 "Signal map")::

    schema = "motoprofile.signal-map/1"     # optional; other versions are refused
    [signals.speed_mps]
    message = "WheelSpeed"   # DBC message name
    signal = "VehicleSpeed"  # DBC signal name
    scale = 0.2777777778     # SI value = decoded value * scale + offset
    offset = 0.0
    [ignition]               # optional: the ignition switch ends a ride
    message = "VehicleStatus"
    signal = "Ignition"
    off_value = 0            # decoded value that means "off"

The four canonical quantities (``speed_mps``, ``susp_front_m``,
``susp_rear_m``, ``lean_rad``) are required; ``lat_deg``, ``lon_deg`` and the
force channels are optional. :func:`check_signal_map` checks a map against a
DBC and names every missing message or signal (with the closest names the
DBC has), so a map that does not fit is refused at start, not discovered as
an empty ride. The shipped demo DBC and its map are :data:`DEMO_DBC` and
:data:`DEMO_SIGNAL_MAP`.

Imports the standard library, cantools, :mod:`onboard.errors`, :mod:`onboard.fileio`
and :mod:`onboard.resample` (the quantity names).
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Generic, Protocol, TypeVar

from onboard.errors import ConfigError, InputError, excerpt
from onboard.fileio import FileErrors, read_toml
from onboard.resample import CANONICAL, OPTIONAL

__all__ = [
    "DEMO_DBC",
    "DEMO_SIGNAL_MAP",
    "SIGNAL_MAP_SCHEMA",
    "IgnitionRef",
    "SignalMap",
    "SignalRef",
    "check_quantity_tables",
    "check_signal_map",
    "load_dbc",
    "load_signal_map",
]

SIGNAL_MAP_SCHEMA = "motoprofile.signal-map/1"
#: The demo DBC and signal map shipped with the package.
DEMO_DBC = Path(str(resources.files("onboard") / "data" / "demo.dbc"))
DEMO_SIGNAL_MAP = Path(str(resources.files("onboard") / "data" / "demo-signals.toml"))


@dataclass(frozen=True)
class SignalRef:
    """One canonical quantity: its DBC message and signal and the SI conversion."""

    quantity: str
    message: str
    signal: str
    scale: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class IgnitionRef:
    """The ignition signal; the ride ends when it decodes to ``off_value``."""

    message: str
    signal: str
    off_value: float = 0.0


class _HasQuantity(Protocol):
    @property
    def quantity(self) -> str: ...


_Ref = TypeVar("_Ref", bound=_HasQuantity)


class QuantityMap(Generic[_Ref]):
    """What every signal map answers (DBC signals here, MF4 channels in
    :class:`onboard.can.mf4.ChannelMap`): its quantities and each one's reference."""

    signals: tuple[_Ref, ...]

    @property
    def quantities(self) -> tuple[str, ...]:
        """Mapped quantities, canonical first."""
        return tuple(r.quantity for r in self.signals)

    def ref(self, quantity: str) -> _Ref:
        """The reference of ``quantity``."""
        for r in self.signals:
            if r.quantity == quantity:
                return r
        raise KeyError(quantity)


@dataclass(frozen=True)
class SignalMap(QuantityMap[SignalRef]):
    """Canonical quantity -> DBC signal, plus the optional ignition signal."""

    signals: tuple[SignalRef, ...]
    ignition: IgnitionRef | None = None
    source: str = ""

    def wanted(self) -> dict[str, tuple[str, ...]]:
        """DBC message -> signal names the map needs (for the decoders)."""
        out: dict[str, list[str]] = {}
        refs: list[tuple[str, str]] = [(r.message, r.signal) for r in self.signals]
        if self.ignition:
            refs.append((self.ignition.message, self.ignition.signal))
        for msg, sig in refs:
            if sig not in out.setdefault(msg, []):
                out[msg].append(sig)
        return {m: tuple(s) for m, s in out.items()}


def load_dbc(path: str | Path) -> Any:
    """A ``cantools`` database from a DBC (or KCD/ARXML/SYM) file; InputError if unusable."""
    import cantools

    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such DBC file; give --dbc with a DBC of your bus")
    try:
        db = cantools.database.load_file(str(p), strict=True)
    except Exception as exc:  # cantools raises many types for a bad file
        raise InputError(f"{p}: not a readable DBC file ({type(exc).__name__}: "
                         f"{excerpt(str(exc), 100)})") from None
    if not hasattr(db, "messages") or not db.messages:
        raise InputError(f"{p}: the DBC defines no CAN messages")
    return db


def _number(table: dict[str, Any], key: str, default: float, where: str) -> float:
    value = table.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"{where}: {key} must be a finite number, got {value!r}")
    return float(value)


def _text(table: dict[str, Any], key: str, where: str) -> str:
    value = table.get(key)
    if not isinstance(value, str) or not value:
        raise ConfigError(f"{where}: {key} must be the name of a DBC "
                          f"{'message' if key == 'message' else 'signal'} (a string)")
    return value


def check_quantity_tables(path: Path, tables: dict[str, Any]) -> None:
    """Refuse a map's ``[signals.<quantity>]`` tables that name an unknown quantity or
    lack a canonical one (a DBC signal map and an MF4 channel map alike)."""
    unknown = sorted(set(tables) - set(CANONICAL) - set(OPTIONAL))
    if unknown:
        raise ConfigError(f"{path}: unknown quantities {unknown}; canonical are "
                          f"{list(CANONICAL)}, optional {list(OPTIONAL)}")
    missing = [q for q in CANONICAL if q not in tables]
    if missing:
        raise ConfigError(f"{path}: the map lacks {missing}; every canonical quantity "
                          f"({', '.join(CANONICAL)}) needs a [signals.<quantity>] table")


def load_signal_map(path: str | Path, db: Any | None = None) -> SignalMap:
    """Read a signal map; with ``db`` also check it against the DBC (:func:`check_signal_map`)."""
    p = Path(path)
    doc = read_toml(p, FileErrors(
        InputError, "signal map", hint=f"give --signals with a TOML map (see {DEMO_SIGNAL_MAP} "
        "for the shape)", invalid=ConfigError, invalid_message="not valid TOML",
        undecodable_is_invalid=True))
    schema = doc.get("schema", SIGNAL_MAP_SCHEMA)
    if schema != SIGNAL_MAP_SCHEMA:
        raise ConfigError(f"{p}: schema {schema!r} is not supported; this version reads "
                          f"{SIGNAL_MAP_SCHEMA!r}")
    stray = sorted(set(doc) - {"schema", "signals", "ignition"})
    if stray:
        raise ConfigError(f"{p}: unknown top-level key(s) {stray}; expected [signals.<quantity>]"
                          " tables and an optional [ignition] table")
    tables = doc.get("signals")
    if not isinstance(tables, dict) or not tables:
        raise ConfigError(f"{p}: no [signals.<quantity>] tables; map at least "
                          f"{', '.join(CANONICAL)}")
    check_quantity_tables(p, tables)
    refs = []
    for q in (*CANONICAL, *OPTIONAL):
        if q not in tables:
            continue
        t = tables[q]
        where = f"{p} [signals.{q}]"
        if not isinstance(t, dict):
            raise ConfigError(f"{where}: must be a table with message, signal, scale, offset")
        extra = sorted(set(t) - {"message", "signal", "scale", "offset"})
        if extra:
            raise ConfigError(f"{where}: unknown key(s) {extra}")
        scale = _number(t, "scale", 1.0, where)
        if scale == 0:
            raise ConfigError(f"{where}: scale must not be 0")
        refs.append(SignalRef(q, _text(t, "message", where), _text(t, "signal", where), scale,
                              _number(t, "offset", 0.0, where)))
    ignition = None
    if "ignition" in doc:
        t = doc["ignition"]
        where = f"{p} [ignition]"
        if not isinstance(t, dict):
            raise ConfigError(f"{where}: must be a table with message, signal, off_value")
        ignition = IgnitionRef(_text(t, "message", where), _text(t, "signal", where),
                               _number(t, "off_value", 0.0, where))
    smap = SignalMap(tuple(refs), ignition, str(p))
    if db is not None:
        check_signal_map(smap, db)
    return smap


def _suggest(name: str, choices: list[str]) -> str:
    close = difflib.get_close_matches(name, choices, n=3, cutoff=0.5)
    return f" (did you mean {', '.join(repr(c) for c in close)}?)" if close else ""


def check_signal_map(smap: SignalMap, db: Any) -> None:
    """Raise :class:`ConfigError` naming every map entry the DBC lacks."""
    names = {m.name: m for m in db.messages}
    problems = []
    entries: list[tuple[str, str, str]] = [(r.quantity, r.message, r.signal)
                                           for r in smap.signals]
    if smap.ignition:
        entries.append(("ignition", smap.ignition.message, smap.ignition.signal))
    for what, msg, sig in entries:
        if msg not in names:
            problems.append(f"{what}: message {msg!r} is not in the DBC"
                            f"{_suggest(msg, list(names))}")
            continue
        signals = [s.name for s in names[msg].signals]
        if sig not in signals:
            problems.append(f"{what}: message {msg!r} has no signal {sig!r}"
                            f"{_suggest(sig, signals)}")
    if problems:
        raise ConfigError(f"the signal map {smap.source or ''} does not fit the DBC: "
                          + "; ".join(problems)
                          + "; fix the names in the map or give the matching --dbc")

"""ASAM MDF 4 (``.mf4``) files of decoded signals: a channel map and the channels read in SI.

Measurement systems (CANape, INCA, data loggers) mostly record physical
signals, already decoded, not CAN frames. Such a file is read with a
*channel map* (TOML) that names, per canonical quantity, the MF4 channel and
the conversion to SI::

    schema = "motoprofile.signal-map/1"
    [signals.speed_mps]
    channel = "VehSpd"       # MF4 channel name
    scale = 0.2777777778     # SI value = channel value * scale + offset
    offset = 0.0
    unit = "km/h"            # optional: the unit the channel must carry

The same four canonical quantities are required as in a DBC signal map, the
optional ones may be mapped too. :func:`is_channel_map` tells the two kinds
of map apart (a table with ``channel`` instead of ``message``/``signal``).

Unit check, where the file states a channel's unit (:func:`check_unit`):
with ``unit`` in the map, the file's unit must be that one; without it, a
unit the table :data:`UNITS` knows for the quantity (``km/h`` for a speed,
``mm`` for a travel, ``deg`` for lean, ...) must go with the map's ``scale``
(its magnitude within 0.1 % of the unit's factor to SI: ``km/h`` needs
0.2777...), and a unit that is no unit of the quantity (``V`` for a speed)
is refused unless the map names it. A channel without a unit is taken as the
map says, and the value checks of :func:`onboard.signals.check_units` (mm
for m, degrees for radians) still apply after conversion.

Channels keep their own time stamps (absolute: the file's start time plus
the channel's offsets), so channels at different rates are resampled onto
the classifier's grid the way CAN signals are (:meth:`onboard.can.session.
RideSession.push_samples`). A file that logs CAN frames (bus logging,
``CAN_DataFrame`` groups) is read as a CAN log instead
(:func:`is_bus_logging`; :class:`Mf4Reader`, python-can's MF4 reader behind
:class:`onboard.can.logreader.FrameReader`, one bus with ``channel``).

Needs asammdf (the ``motoprofile[mf4]`` extra). A compressed file
(``.mf4.gz`` ...) is inflated into memory, never to disk: asammdf seeks.

Imports the standard library, numpy, asammdf (when reading),
:mod:`onboard.compression`, :mod:`onboard.errors`, :mod:`onboard.fileio` and
:mod:`onboard.can` modules above it (dbc, logreader).
"""

from __future__ import annotations

import contextlib
import difflib
import gc
import io
import math
import sys
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from onboard.can.dbc import SIGNAL_MAP_SCHEMA, QuantityMap, check_quantity_tables
from onboard.can.logreader import PythonCanReader
from onboard.compression import open_binary, split_suffix
from onboard.errors import ConfigError, InputError, SignalError, excerpt
from onboard.fileio import FileErrors, read_toml
from onboard.resample import CANONICAL, OPTIONAL

__all__ = [
    "UNITS",
    "ChannelMap",
    "ChannelRef",
    "Mf4Reader",
    "Mf4Signals",
    "check_unit",
    "is_bus_logging",
    "is_channel_map",
    "load_channel_map",
    "open_mdf",
    "read_mf4_signals",
]

_SPEED = {"m/s": 1.0, "km/h": 1 / 3.6, "mph": 0.44704}
_LENGTH = {"m": 1.0, "mm": 1e-3, "cm": 1e-2}
_ANGLE = {"rad": 1.0, "deg": math.pi / 180.0}
_GEO = {"deg": 1.0, "rad": 180.0 / math.pi}
_FORCE = {"n": 1.0, "kn": 1e3}
#: Quantity -> unit (normalised, see :func:`normalise_unit`) -> factor to the
#: quantity's unit (SI; degrees for latitude and longitude).
UNITS: dict[str, dict[str, float]] = {
    "speed_mps": _SPEED, "susp_front_m": _LENGTH, "susp_rear_m": _LENGTH,
    "lean_rad": _ANGLE, "lat_deg": _GEO, "lon_deg": _GEO,
    "fx_front_n": _FORCE, "fz_front_n": _FORCE, "fx_rear_n": _FORCE, "fz_rear_n": _FORCE,
}
_ALIASES = {"kmh": "km/h", "kph": "km/h", "km/hr": "km/h", "m/sec": "m/s", "mps": "m/s",
            "°": "deg", "grad": "deg", "degree": "deg", "degrees": "deg", "radian": "rad",
            "radians": "rad", "newton": "n", "mi/h": "mph"}
_SCALE_RTOL = 1e-3


def normalise_unit(unit: str) -> str:
    """A unit string as the table :data:`UNITS` spells it (lower case, aliases resolved)."""
    u = unit.strip().lower().replace(" ", "")
    return _ALIASES.get(u, u)


@dataclass(frozen=True)
class ChannelRef:
    """One canonical quantity: its MF4 channel, the SI conversion, the expected unit."""

    quantity: str
    channel: str
    scale: float = 1.0
    offset: float = 0.0
    unit: str | None = None


@dataclass(frozen=True)
class ChannelMap(QuantityMap[ChannelRef]):
    """Canonical quantity -> MF4 channel (the shape of :class:`onboard.can.dbc.SignalMap`
    that :class:`onboard.can.session.RideSession` needs: quantities, no ignition)."""

    signals: tuple[ChannelRef, ...]
    source: str = ""
    ignition: None = None


#: A missing map is an input error, one that is no TOML document a configuration error.
_MAP_FILE = FileErrors(InputError, "signal map", invalid=ConfigError,
                       invalid_message="not valid TOML", undecodable_is_invalid=True)


def _read_toml(path: Path) -> dict[str, Any]:
    return read_toml(path, _MAP_FILE)


def is_channel_map(path: str | Path) -> bool:
    """Whether the signal map at ``path`` names MF4 channels (``channel = ...``)."""
    try:
        doc = _read_toml(Path(path))
    except (InputError, ConfigError):
        return False
    tables = doc.get("signals")
    return isinstance(tables, dict) and any(isinstance(t, dict) and "channel" in t
                                            for t in tables.values())


def _number(t: dict[str, Any], key: str, default: float, where: str) -> float:
    v = t.get(key, default)
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise ConfigError(f"{where}: {key} must be a finite number, got {v!r}")
    return float(v)


def load_channel_map(path: str | Path) -> ChannelMap:
    """Read a channel map (module docstring); ConfigError naming what is wrong."""
    p = Path(path)
    doc = _read_toml(p)
    schema = doc.get("schema", SIGNAL_MAP_SCHEMA)
    if schema != SIGNAL_MAP_SCHEMA:
        raise ConfigError(f"{p}: schema {schema!r} is not supported; this version reads "
                          f"{SIGNAL_MAP_SCHEMA!r}")
    stray = sorted(set(doc) - {"schema", "signals"})
    if stray:
        raise ConfigError(f"{p}: unknown top-level key(s) {stray}; a channel map has "
                          "[signals.<quantity>] tables only")
    tables = doc.get("signals")
    if not isinstance(tables, dict) or not tables:
        raise ConfigError(f"{p}: no [signals.<quantity>] tables")
    check_quantity_tables(p, tables)
    refs = []
    for q in (*CANONICAL, *OPTIONAL):
        if q not in tables:
            continue
        t = tables[q]
        where = f"{p} [signals.{q}]"
        if not isinstance(t, dict) or not isinstance(t.get("channel"), str) or not t["channel"]:
            raise ConfigError(f"{where}: needs channel = \"<MF4 channel name>\" (a channel map"
                              " names MF4 channels in every table)")
        extra = sorted(set(t) - {"channel", "scale", "offset", "unit"})
        if extra:
            raise ConfigError(f"{where}: unknown key(s) {extra}; a channel table has channel,"
                              " scale, offset and unit")
        scale = _number(t, "scale", 1.0, where)
        if scale == 0:
            raise ConfigError(f"{where}: scale must not be 0")
        unit = t.get("unit")
        if unit is not None and not isinstance(unit, str):
            raise ConfigError(f"{where}: unit must be a string such as \"km/h\"")
        refs.append(ChannelRef(q, t["channel"], scale, _number(t, "offset", 0.0, where), unit))
    return ChannelMap(tuple(refs), str(p))


def check_unit(ref: ChannelRef, file_unit: str, where: str) -> None:
    """Raise :class:`SignalError` if ``file_unit`` does not go with ``ref`` (module docstring)."""
    if not file_unit.strip():
        return
    have = normalise_unit(file_unit)
    if ref.unit is not None:
        if normalise_unit(ref.unit) != have:
            raise SignalError(f"{where}: channel {ref.channel!r} is in {file_unit!r}, the map "
                              f"says unit = {ref.unit!r} for {ref.quantity}: incompatible "
                              "units; fix the map's unit and scale")
        return
    table = UNITS[ref.quantity]
    si = ref.quantity.rsplit("_", 1)[-1].replace("mps", "m/s")
    if have not in table:
        raise SignalError(
            f"{where}: channel {ref.channel!r} is in {file_unit!r}, which is no unit of "
            f"{ref.quantity} (known: {', '.join(table)}): incompatible units; if the map's "
            f"scale converts it to {si}, say so with unit = {file_unit!r} in "
            f"[signals.{ref.quantity}]")
    factor = table[have]
    if abs(abs(ref.scale) - factor) > _SCALE_RTOL * factor:
        raise SignalError(
            f"{where}: channel {ref.channel!r} is in {file_unit!r}, but the map's scale "
            f"{ref.scale:g} does not convert {file_unit} to {si} (that takes scale = "
            f"{factor:.10g}): incompatible units; fix scale in [signals.{ref.quantity}] (or "
            f"state unit = {file_unit!r} there if the scale is meant)")


def open_mdf(path: str | Path) -> Any:
    """An asammdf ``MDF`` of ``path`` (a compressed one inflated into memory)."""
    try:
        from asammdf import MDF
    except ImportError:
        raise ConfigError(f"{path}: reading .mf4 needs asammdf; install it with "
                          "pip install 'motoprofile[mf4]'") from None
    p = Path(path)
    source: Any = str(p)
    if split_suffix(p)[1] is not None:
        stream, raw = open_binary(p)
        with stream:
            source = io.BytesIO(stream.read())
        if raw is not None and raw.damage is not None:
            raise InputError(f"{p}: the compressed stream is damaged after {raw.bytes_read} "
                             f"bytes ({type(raw.damage).__name__}); an MF4 is read whole, "
                             "so the file cannot be used: recompress it from the original")
    with _quiet_half_built_mdf():
        try:
            return MDF(source)
        except Exception as exc:  # asammdf raises many types for a file that is no MDF
            why = f"{type(exc).__name__}: {excerpt(str(exc), 100)}"
        gc.collect()  # the half-built MDF4 goes now, while its __del__ is quieted
    raise InputError(f"{p}: not a readable ASAM MDF file ({why})")


@contextlib.contextmanager
def _quiet_half_built_mdf() -> Iterator[None]:
    """asammdf's ``MDF4.__del__`` fails on an object whose opening failed (it has no
    ``_file`` yet) and Python prints that as "Exception ignored in ..." with a
    traceback; swallow exactly that one, pass everything else on."""
    previous = sys.unraisablehook

    def hook(unraisable: Any) -> None:
        if (isinstance(unraisable.exc_value, AttributeError)
                and str(getattr(unraisable.object, "__module__", "")).startswith("asammdf")):
            return
        previous(unraisable)

    sys.unraisablehook = hook
    try:
        yield
    finally:
        sys.unraisablehook = previous


def is_bus_logging(path: str | Path) -> bool:
    """Whether an MF4 logs CAN frames (a ``CAN_DataFrame`` channel group): read it as a
    CAN log with a DBC; else its channels are decoded signals (a channel map)."""
    try:
        mdf = open_mdf(path)
    except (InputError, ConfigError):
        return True  # let the CAN-log reader say what is wrong with it
    try:
        return any(ch.name == "CAN_DataFrame" for g in mdf.groups for ch in g.channels)
    finally:
        mdf.close()


@dataclass
class Mf4Signals:
    """The mapped channels of a decoded-signal MF4: per quantity its time stamps (s,
    absolute) and SI values, the file's units, and notes."""

    samples: dict[str, tuple[np.ndarray, np.ndarray]]
    units: dict[str, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def _suggest(name: str, names: list[str]) -> str:
    close = difflib.get_close_matches(name, names, n=3, cutoff=0.5)
    return f" (did you mean {', '.join(repr(c) for c in close)}?)" if close else ""


def read_mf4_signals(path: str | Path, cmap: ChannelMap) -> Mf4Signals:
    """Read the channels ``cmap`` names, converted to SI (rules in the module docstring).

    Raises
    ------
    SignalError
        A mapped channel the file lacks (all of them named, with what the file
        has), a unit that does not fit, a channel with no numeric samples.
    InputError
        Not a readable MF4.
    """
    p = Path(path)
    mdf = open_mdf(p)
    try:
        names = sorted(n for n in mdf.channels_db if n not in ("time", "t"))
        missing = [r for r in cmap.signals if r.channel not in mdf.channels_db]
        if missing:
            listed = ", ".join(names[:40]) + (f", ... ({len(names)} in all)"
                                              if len(names) > 40 else "")
            told = "; ".join(f"{r.quantity}: {r.channel!r}{_suggest(r.channel, names)}"
                             for r in missing)
            raise SignalError(f"{p}: the file has no channel {told}; its channels are "
                              f"{listed or 'none'}; fix channel = ... in {cmap.source}")
        start_s = float(mdf.header.start_time.timestamp())
        out = Mf4Signals({})
        for ref in cmap.signals:
            where = f"{p}"
            occurrences = mdf.whereis(ref.channel)
            group, index = occurrences[0]
            if len(occurrences) > 1:
                out.notes.append(f"channel {ref.channel!r} is in {len(occurrences)} groups; "
                                 f"group {group} is used")
            sig = mdf.get(ref.channel, group=group, index=index, raw=False)
            unit = str(sig.unit or "")
            check_unit(ref, unit, where)
            values = np.asarray(sig.samples)
            if values.dtype.kind not in "iufb":
                raise SignalError(f"{p}: channel {ref.channel!r} holds {values.dtype} values, "
                                  f"not numbers; {ref.quantity} needs a numeric channel")
            t = np.asarray(sig.timestamps, dtype=np.float64) + start_s
            v = values.astype(np.float64) * ref.scale + ref.offset
            out.samples[ref.quantity] = (t, v)
            out.units[ref.quantity] = unit
        return out
    finally:
        mdf.close()


class Mf4Reader(PythonCanReader):
    """An MF4 of CAN bus logging (:func:`is_bus_logging`), read by python-can's ``MF4Reader``."""

    format_name = "ASAM MDF4"
    reader_name = "MF4Reader"

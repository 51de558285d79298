"""Reader for OpenCRG road surface files (``.crg``, ASAM OpenCRG 1.x).

A CRG file is a curved regular grid: ``nu`` cross sections ``du`` apart along
a reference line (u) by ``nv`` long sections at lateral positions v (positive
to the left), holding the elevation relative to the reference line. The file
is an IPLOS text header (named blocks ``$CT``, ``$ROAD_CRG``,
``$ROAD_CRG_OPTS``, ``$ROAD_CRG_MODS``, ``$KD_DEFINITION`` each closed by a
``$`` line) followed, after a ``$$$$`` line, by the data rows.

Supported (the four data formats of OpenCRG 1.x)
-------------------------------------------------
- ``KRBI`` / ``KDBI``: big-endian float32 / float64, rows written one after
  the other, padded with NaN to 80-byte records;
- ``LRFI`` / ``LDFI``: text, 10 / 20 characters per value, 8 / 4 values per
  80-character line, each row starting on a new line; a value that is not a
  number (``*missing*``, ``**unused**``, asterisks) reads as NaN.
- Data channels ``reference line phi,rad``, ``reference line slope,m/m``,
  ``reference line banking,m/m`` (without them, the header's start heading,
  slope and banking hold for the whole road) and the long sections, either numbered
  (``long section 3,m``: v from ``long_section_v_right`` and
  ``long_section_v_increment``) or positioned (``long section at v = 1.25,m``,
  sorted by v).

Anything else raises :class:`~onboard.errors.InputError` naming it: other
format codes, data channels of u, x or y positions, unknown channels, and
``$ROAD_CRG_FILE`` includes. A truncated or corrupt file (too few data
values, a number that cannot be read, a header without data) raises
:class:`InputError` too.

Semantics follow the OpenCRG C library (the reference loader), not the
MATLAB tools where the two differ: ``U:`` lines are ignored (u comes from
``reference_line_start_u`` and ``reference_line_increment``, defaults 0 and
0.01 m); numbered long sections start at ``long_section_v_right`` (default 0,
where the MATLAB tools centre them). The number of cross sections is what the
data holds (trailing all-NaN rows of binary padding dropped); where
``reference_line_end_u`` is given it must agree, except that binary data
beyond it is ignored as the C library does. Headings, slopes and bankings
must be finite and data values may be NaN but not infinite. The reference
line is integrated from the headings like the C library: forward from the
start point, and where the header gives the end point too, blended with the
backward integration from the end.

The grid is returned as stored: ``$ROAD_CRG_MODS`` modifiers (and the C
library's default modifiers, which move the start to the origin and fill NaN
at the road edges) are *not* applied; they are returned for the caller to
inspect. This matches ``pycrg.DataSet.open(path, apply_modifiers=False)``.

Only replay reads CRG roads (the ones it rides and its short tracks, beside
:mod:`replay.opencrg`, the writer); onboard never does. Errors stay
:class:`onboard.errors.InputError`, the class every file reader raises for
a file it cannot read.

Imports numpy and :mod:`onboard.errors`.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from onboard.errors import InputError

__all__ = ["SUPPORTED_FORMATS", "CrgRoad", "read_crg"]

#: Data formats this reader understands (the ``#:`` code of ``$KD_DEFINITION``).
SUPPORTED_FORMATS: tuple[str, ...] = ("KRBI", "KDBI", "LRFI", "LDFI")

_DEFAULT_INC_M = 0.01  # the C library's fallback for u and v increments
_NUMBER = re.compile(r"[ \t]*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eEdD][+-]?\d+)?)")
_POSITIONED = re.compile(r"long\s+section\s+at\s+v\s*=\s*(\S+)$", re.IGNORECASE)
_NUMBERED = re.compile(r"long\s+section\s+(\S+)$", re.IGNORECASE)
_ALLOWED = np.zeros(256, dtype=bool)
_ALLOWED[np.frombuffer(b"0123456789+-.eEdD ", dtype=np.uint8)] = True


@dataclass(frozen=True, eq=False)
class CrgRoad:
    """An OpenCRG road surface as stored in the file.

    Arrays are read-only. Elevations and lengths in m, angles in rad.

    Attributes
    ----------
    u_m:
        u of each cross section along the reference line, shape (nu,).
    v_m:
        Lateral position of each long section, positive to the left,
        ascending, shape (nv,).
    z_m:
        Elevation relative to the reference line, shape (nu, nv); NaN where
        the file has no value (often at the road edges).
    x_m, y_m:
        Reference line position at each cross section, shape (nu,).
    phi_rad:
        Reference line heading, shape (nu,): ``phi_rad[i]`` is the heading of
        the segment from cross section ``i - 1`` to ``i``; ``phi_rad[0]`` is
        the start heading.
    slope_mpm:
        Reference line slope dz/du with the same convention as ``phi_rad``
        (``slope_mpm[0]`` is the start slope), shape (nu,).
    banking_mpm:
        Cross slope dz/dv (positive when the left side is higher) at each
        cross section, shape (nu,).
    ref_z_m:
        Reference line elevation at each cross section, shape (nu,).
    data_format:
        The file's data format, one of :data:`SUPPORTED_FORMATS`.
    road:
        All ``$ROAD_CRG`` entries, lower-case keys, as numbers.
    options, modifiers:
        ``$ROAD_CRG_OPTS`` and ``$ROAD_CRG_MODS`` entries (``None`` without
        such a block; an empty dict for an empty block). Not applied.
    comment:
        Text of the ``$CT`` blocks.
    """

    u_m: np.ndarray
    v_m: np.ndarray
    z_m: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    phi_rad: np.ndarray
    slope_mpm: np.ndarray
    banking_mpm: np.ndarray
    ref_z_m: np.ndarray
    data_format: str
    road: dict[str, float] = field(default_factory=dict)
    options: dict[str, float] | None = None
    modifiers: dict[str, float] | None = None
    comment: str = ""

    @property
    def du_m(self) -> float:
        """Distance between cross sections along the reference line, in m."""
        return float((self.u_m[-1] - self.u_m[0]) / (self.u_m.size - 1))

    @property
    def length_m(self) -> float:
        """Length of the reference line from the first to the last cross section, in m."""
        return float(self.u_m[-1] - self.u_m[0])

    @property
    def elevation_m(self) -> np.ndarray:
        """Absolute elevation at the grid nodes, shape (nu, nv), in m.

        ``z_m + ref_z_m + banking_mpm * v_m``, what OpenCRG evaluates there.
        """
        return self.z_m + self.ref_z_m[:, None] + self.banking_mpm[:, None] * self.v_m[None, :]

    @property
    def curvature_1pm(self) -> np.ndarray:
        """Reference line curvature in 1/m at each cross section, shape (nu,).

        The change of heading between the two segments meeting at cross
        section ``i``, divided by ``du``; NaN at the first and last cross
        section, where only one segment meets.
        """
        c = np.full(self.u_m.shape, np.nan)
        c[1:-1] = np.diff(np.unwrap(self.phi_rad[1:])) / self.du_m
        return c

    @property
    def complete_lines(self) -> np.ndarray:
        """Which long sections have no NaN, shape (nv,) bool."""
        return ~np.isnan(self.z_m).any(axis=0)


@dataclass(frozen=True)
class _Header:
    road: dict[str, float]
    options: dict[str, float] | None
    modifiers: dict[str, float] | None
    comment: str
    data_format: str
    channels: list[tuple[str, str]]  # (name, unit) of the D: lines, in file order


def _number(text: str, what: str) -> float:
    match = _NUMBER.match(text)
    value = float(match.group(1).replace("d", "e").replace("D", "e")) if match else math.nan
    if not math.isfinite(value):
        raise InputError(f"{what}: {text.strip()!r} is not a finite number; fix the CRG header")
    return value


def _entry(line: str, what: str) -> tuple[str, float] | None:
    content = line.split("!", 1)[0]
    if "=" not in content:
        return None
    key, value = content.split("=", 1)
    key = key.strip().lower()
    return (key, _number(value, f"{what} entry {key!r}")) if key else None


def _lines(raw: bytes) -> Iterator[tuple[str, int]]:
    """Lines of the file (latin-1, without line end) and the offset after each."""
    pos = 0
    while pos < len(raw):
        end = raw.find(b"\n", pos)
        stop = len(raw) if end < 0 else end + 1
        yield raw[pos:stop].decode("latin-1").rstrip("\r\n"), stop
        pos = stop


def _parse_header(raw: bytes, name: str) -> tuple[_Header, bytes]:
    """The header blocks, and the data bytes after the ``$$$$`` line."""
    road: dict[str, float] = {}
    options: dict[str, float] | None = None
    modifiers: dict[str, float] | None = None
    comment: list[str] = []
    data_format = ""
    channels: list[tuple[str, str]] = []
    section: str | None = None
    data: bytes | None = None
    for line, offset in _lines(raw):
        stripped = line.strip()
        if section is None and stripped.startswith("$$$$"):
            data = raw[offset:]
            break
        if section is not None:
            if (section in ("ct", "file") and line.startswith("$")) or (
                section not in ("ct", "file") and stripped.startswith("$")
            ):
                section = None
                continue
            if section == "ct":
                comment.append(line)
                continue
        elif stripped.startswith("$"):
            upper = stripped.upper()
            if upper.startswith("$ROAD_CRG_MODS"):
                section, modifiers = "mods", {}
            elif upper.startswith("$ROAD_CRG_OPTS"):
                section, options = "opts", {}
            elif upper.startswith("$ROAD_CRG_FILE"):
                raise InputError(
                    f"{name}: $ROAD_CRG_FILE (data in another file) is not supported; "
                    "merge the files into one CRG file"
                )
            elif upper.startswith("$ROAD_CRG_MPRO"):
                section = "mpro"  # map projection: not needed here, skipped
            elif upper.startswith("$ROAD_CRG"):
                section = "road"
            elif upper.startswith("$CT"):
                section = "ct"
            elif upper.startswith("$KD_DEFINITION"):
                section = "kd"
            else:
                section = None  # "$" or "$!..." separators outside blocks
            continue
        if not stripped or stripped.startswith("*"):
            continue
        if section in ("road", "opts", "mods"):
            block = {"road": "$ROAD_CRG", "opts": "$ROAD_CRG_OPTS", "mods": "$ROAD_CRG_MODS"}
            entry = _entry(line, f"{name}: {block[section]}")
            if entry is None:
                continue
            target = road if section == "road" else options if section == "opts" else modifiers
            if target is not None:
                target[entry[0]] = entry[1]
        elif section == "kd":
            content = stripped.split("!", 1)[0].strip()
            tag = content[:2].upper()
            if tag == "#:":
                data_format = content[2:6].strip().upper()
            elif tag == "D:":
                parts = [p.strip() for p in content[2:].split(",")]
                channels.append((parts[0], parts[1] if len(parts) > 1 else ""))
            # "U:" lines are ignored, as by the C library.
    if data is None:
        raise InputError(
            f"{name}: no data section (no '$$$$' line after the header); "
            "the file is truncated or not an OpenCRG file"
        )
    if not data_format:
        raise InputError(f"{name}: $KD_DEFINITION has no '#:' data format line")
    if data_format not in SUPPORTED_FORMATS:
        raise InputError(
            f"{name}: data format {data_format!r} is not supported; "
            f"supported are {', '.join(SUPPORTED_FORMATS)}"
        )
    if not channels:
        raise InputError(f"{name}: $KD_DEFINITION defines no data channels ('D:' lines)")
    return _Header(road, options, modifiers, "\n".join(comment), data_format, channels), data


@dataclass(frozen=True)
class _Layout:
    phi: int | None
    slope: int | None
    bank: int | None
    z_columns: np.ndarray  # data column of each long section, in ascending v
    v_m: np.ndarray


def _layout(header: _Header, name: str) -> _Layout:
    roles: dict[str, int] = {}
    positioned: list[tuple[float, int]] = []
    numbered: list[tuple[float, int]] = []
    units = {"reference line phi": "rad", "reference line slope": "m/m",
             "reference line banking": "m/m"}
    for column, (channel, unit) in enumerate(header.channels):
        lower = " ".join(channel.lower().split())
        if lower in units:
            if unit.lower() != units[lower]:
                raise InputError(
                    f"{name}: channel {channel!r} must be in {units[lower]}, not {unit!r}"
                )
            if lower in roles:
                raise InputError(f"{name}: channel {channel!r} is defined twice")
            roles[lower] = column
            continue
        pos = _POSITIONED.match(lower)
        num = None if pos else _NUMBERED.match(lower)
        if pos or num:
            if unit.lower() != "m":
                raise InputError(f"{name}: long section {channel!r} must be in m, not {unit!r}")
            target = positioned if pos else numbered
            text = (pos or num).group(1)  # type: ignore[union-attr]
            target.append((_number(text, f"{name}: channel {channel!r}"), column))
        elif lower.startswith("reference line"):
            raise InputError(
                f"{name}: data channel {channel!r} is not supported (only reference line "
                "phi, slope and banking); write the reference line as headings"
            )
        else:
            raise InputError(f"{name}: unknown data channel {channel!r}")
    if positioned and numbered:
        raise InputError(f"{name}: long sections are both numbered and positioned; use one way")
    sections = sorted(positioned or numbered)
    if len(sections) < 2:
        raise InputError(f"{name}: at least 2 long sections are needed, found {len(sections)}")
    keys = np.array([k for k, _ in sections])
    columns = np.array([c for _, c in sections], dtype=np.intp)
    if positioned:
        if np.min(np.diff(keys)) < 1e-6:
            raise InputError(f"{name}: two long sections are less than 1e-6 m apart")
        v = keys
    else:
        if not np.array_equal(keys, np.arange(1, len(keys) + 1)):
            raise InputError(f"{name}: long sections must be numbered 1..{len(keys)}")
        v_right = header.road.get("long_section_v_right", 0.0)
        v_inc = header.road.get("long_section_v_increment", _DEFAULT_INC_M)
        if not v_inc > 0:
            raise InputError(f"{name}: long_section_v_increment must be positive, got {v_inc}")
        v = v_right + v_inc * np.arange(len(keys))
    return _Layout(
        roles.get("reference line phi"),
        roles.get("reference line slope"),
        roles.get("reference line banking"),
        columns,
        v.astype(np.float64),
    )


def _binary_rows(data: bytes, fmt: str, nchan: int, expected: int | None, name: str) -> np.ndarray:
    dtype = np.dtype(">f4" if fmt == "KRBI" else ">f8")
    count = len(data) // dtype.itemsize
    with np.errstate(invalid="ignore"):  # signalling NaNs are NaN too
        values = np.frombuffer(data, dtype=dtype, count=count).astype(np.float64)
    rows = count // nchan
    if expected is not None:
        if rows < expected:
            raise InputError(
                f"{name}: the data holds {rows} complete cross sections but the header "
                f"(reference_line_end_u) says {expected}; the file is truncated"
            )
        rows = expected
    table = values[: rows * nchan].reshape(rows, nchan)
    if expected is None:
        # Kernel formats pad the last 80-byte record with NaN: drop all-NaN rows.
        while rows and np.isnan(table[rows - 1]).all():
            rows -= 1
        table = table[:rows]
    return table


def _text_rows(data: bytes, fmt: str, nchan: int, name: str) -> np.ndarray:
    width = 10 if fmt == "LRFI" else 20
    per_line = 80 // width
    lines = [ln.rstrip(b"\r") for ln in data.split(b"\n")]
    lines = [ln[:80] for ln in lines if ln.strip()]
    per_row = -(-nchan // per_line)
    if len(lines) % per_row:
        raise InputError(
            f"{name}: {len(lines)} data lines do not make whole cross sections of "
            f"{per_row} lines each; the file is truncated"
        )
    padded = b"".join(ln.ljust(80) for ln in lines)
    grid = np.frombuffer(padded, dtype=np.uint8).reshape(-1, per_row * per_line, width)
    codes = grid[:, :nchan, :].reshape(-1, width).copy()
    # A field with any character that cannot be part of a number is a NaN
    # placeholder (such as "*missing*"), as in the C library.
    placeholder = ~_ALLOWED[codes].all(axis=1)
    codes[np.isin(codes, (ord("d"), ord("D")))] = ord("e")  # Fortran exponents
    fields = codes.view(f"S{width}").ravel()
    fields[placeholder] = b"nan"
    try:
        with np.errstate(over="ignore"):  # 1e999 reads as inf, rejected by the caller
            values = fields.astype(np.float64)
    except ValueError:
        for index, text in enumerate(fields.tolist()):
            try:
                float(text)
            except ValueError:
                row, col = divmod(index, nchan)
                raise InputError(
                    f"{name}: cannot read value {text.decode('latin-1')!r} of cross section "
                    f"{row + 1}, channel {col + 1}; the file is truncated or corrupt"
                ) from None
        raise  # pragma: no cover - astype failed although every field parses
    return values.reshape(-1, nchan)


def _blend(start: float, end: float | None, steps: np.ndarray) -> np.ndarray:
    """Integrate ``p[i] = p[i-1] + steps[i]`` from ``start``; with ``end``, as the C library.

    With an end value, the C library integrates backward from the end and
    then forward with weight ``i/(n-1)`` on the backward result at step ``i``;
    the forward-minus-backward difference then decays as
    ``prod(1 - j/(n-1))``, which is computed here in closed form.
    """
    n = steps.shape[0]
    forward = start + np.concatenate(([0.0], np.cumsum(steps[1:])))
    if end is None or n < 2:
        return forward
    backward = forward - forward[-1] + end
    decay = np.cumprod(np.concatenate(([1.0], 1.0 - np.arange(1, n) / (n - 1))))
    return backward + (start - backward[0]) * decay


def _blend_z(start: float, end: float | None, steps: np.ndarray) -> np.ndarray:
    """Reference line elevation from slopes, as the C library integrates it.

    Its blend for z weights step ``i + 1`` by ``i/(n-1)`` and keeps the
    backward value at the end (one step off from the x/y blend); the two agree
    whenever the header's end elevation fits the slopes.
    """
    n = steps.shape[0]
    forward = start + np.concatenate(([0.0], np.cumsum(steps[1:])))
    if end is None or n < 3:
        return forward
    backward = forward - forward[-1] + end
    factors = np.concatenate(([1.0], 1.0 - np.arange(0, n - 2) / (n - 1)))
    decay = np.cumprod(factors)
    out = backward.copy()
    out[: n - 1] += (start - backward[0]) * decay
    return out


def _reference_channels(
    table: np.ndarray, layout: _Layout, road: dict[str, float], name: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Heading, slope and banking per cross section, from channels or header constants."""
    nu = table.shape[0]
    out = []
    for column, key in (
        (layout.phi, "reference_line_start_phi"),
        (layout.slope, "reference_line_start_s"),
        (layout.bank, "reference_line_start_b"),
    ):
        start = road.get(key, 0.0)
        values = np.full(nu, start) if column is None else table[:, column].copy()
        if column is not None and key != "reference_line_start_b":
            values[0] = start  # the first value of phi and slope is not used
        out.append(values)
    phi, slope, bank = out
    for channel, values in (("phi", phi[1:]), ("slope", slope[1:]), ("banking", bank)):
        if not np.isfinite(values).all():
            raise InputError(
                f"{name}: the reference line {channel} channel has NaN or inf; "
                "every cross section needs a value"
            )
    return phi, slope, bank


def read_crg(path: str | os.PathLike[str]) -> CrgRoad:
    """Read an OpenCRG file into a :class:`CrgRoad` (modifiers not applied).

    Parameters
    ----------
    path:
        The ``.crg`` file (formats KRBI, KDBI, LRFI, LDFI; see the module docstring).

    Raises
    ------
    InputError:
        The file cannot be read, is truncated or corrupt, or uses a format or
        channel this reader does not support (the message names it).
    """
    name = os.fspath(path)
    try:
        with open(name, "rb") as stream:
            raw = stream.read()
    except OSError as exc:
        raise InputError(f"cannot read CRG file {name!r}: {exc.strerror}") from exc
    header, data = _parse_header(raw, name)
    layout = _layout(header, name)
    road = header.road
    nchan = len(header.channels)
    u0 = road.get("reference_line_start_u", 0.0)
    du = road.get("reference_line_increment", _DEFAULT_INC_M)
    if not (math.isfinite(du) and du > 0):
        raise InputError(f"{name}: reference_line_increment must be positive, got {du}")
    expected = None
    if "reference_line_end_u" in road:
        steps = (road["reference_line_end_u"] - u0) / du
        if not (math.isfinite(steps) and 0 <= steps < 1e12):
            raise InputError(
                f"{name}: reference_line_end_u = {road['reference_line_end_u']} does not fit "
                f"reference_line_start_u = {u0} and increment {du}"
            )
        expected = round(steps) + 1
    if header.data_format in ("KRBI", "KDBI"):
        table = _binary_rows(data, header.data_format, nchan, expected, name)
    else:
        table = _text_rows(data, header.data_format, nchan, name)
        if expected is not None and table.shape[0] != expected:
            raise InputError(
                f"{name}: the data holds {table.shape[0]} cross sections but the header "
                f"(reference_line_end_u) says {expected}; the file is truncated or inconsistent"
            )
    infinite = int(np.isinf(table).sum())
    if infinite:
        raise InputError(f"{name}: {infinite} data values are infinite; the file is corrupt")
    nu = table.shape[0]
    if nu < 2:
        raise InputError(f"{name}: at least 2 cross sections are needed, found {nu}")

    phi, slope, bank = _reference_channels(table, layout, road, name)
    x0 = road.get("reference_line_start_x", 0.0)
    y0 = road.get("reference_line_start_y", 0.0)
    # The C library blends in the end point only for a line given by headings.
    has_end = layout.phi is not None and {"reference_line_end_x", "reference_line_end_y"} <= set(
        road
    )
    x = _blend(x0, road["reference_line_end_x"] if has_end else None, du * np.cos(phi))
    y = _blend(y0, road["reference_line_end_y"] if has_end else None, du * np.sin(phi))
    z0 = road.get("reference_line_start_z", 0.0)
    if layout.slope is None and slope[0] == 0.0:
        ref_z = np.full(nu, z0)
    else:
        ref_z = _blend_z(z0, road.get("reference_line_end_z"), du * slope)

    arrays = {
        "u_m": u0 + du * np.arange(nu, dtype=np.float64),
        "v_m": layout.v_m,
        "z_m": np.ascontiguousarray(table[:, layout.z_columns]),
        "x_m": x,
        "y_m": y,
        "phi_rad": phi,
        "slope_mpm": slope,
        "banking_mpm": bank,
        "ref_z_m": ref_z,
    }
    for array in arrays.values():
        array.setflags(write=False)
    return CrgRoad(
        **arrays,
        data_format=header.data_format,
        road=dict(road),
        options=header.options,
        modifiers=header.modifiers,
        comment=header.comment,
    )

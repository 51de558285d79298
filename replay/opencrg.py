"""OpenCRG writer for virtual tracks (ASAM OpenCRG 1.x, binary ``KRBI``).

A CRG file is a curved regular grid (see :mod:`replay.crg`, the reader):
``nu`` cross sections ``du`` apart along a reference line given by its
headings, by ``nv`` long sections at lateral positions ``v`` (positive to
the left). This writer streams the grid row by row, so a 1,000 km track never
has to be in memory:

- header blocks ``$CT`` (the comment), an empty ``$ROAD_CRG_MODS`` (so that
  loaders apply no default modifiers: the start stays at the origin and
  nothing is filled), ``$ROAD_CRG`` (u range and increment, equidistant
  long sections, start pose, end heading) and ``$KD_DEFINITION`` with the channels
  ``reference line phi,rad`` and ``long section 1..nv,m``;
- data: big-endian float32 rows ``phi, z_1 .. z_nv``, padded with NaN to
  whole 80-byte records; ``phi`` of row ``i`` is the heading of the segment
  from cross section ``i - 1`` to ``i`` (row 0's is unused and NaN; the
  header holds the start heading), wrapped to ``[-pi, pi]``.

The reference line has no slope or banking: the whole elevation is in the
grid. The segment headings are the trajectory's heading at the middle of
each segment, which is the chord direction of an arc exactly and of a
clothoid to ``O(c' du^2)``.

:func:`ridden_profile_m` picks the long section of a road read by
:func:`replay.crg.read_crg` that replay's commands ride.

OpenCRG's consistency check refuses a reference line whose centre of
curvature lies on the road (``|c| v_max >= 1``); :func:`write_crg` raises
:class:`replay.errors.OutputError` before writing such a file.

Imports numpy, :mod:`replay.errors`, :mod:`replay.crg` (types only) and the
standard library.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from replay.errors import OutputError, ReplayError

if TYPE_CHECKING:
    from replay.crg import CrgRoad

__all__ = ["CRG_ROW_BLOCK", "ridden_profile_m", "write_crg"]

#: Cross sections written per block.
CRG_ROW_BLOCK = 1 << 18
_RECORD_FLOATS = 20  # 80 bytes of float32
_MAX_HEADER_LINE = 72


def _line(key: str, value: float) -> str:
    return f"{key:<25} = {value:24.16e}"


def _header(nu: int, du_m: float, v_m: np.ndarray, start_phi: float, end_phi: float,
            comment: Iterable[str]) -> bytes:
    nv = v_m.size
    lines = ["$CT"]
    for text in comment:
        for ln in str(text).splitlines() or [""]:
            if ln.startswith("$"):
                raise OutputError(f"CRG comment lines must not start with '$': {ln!r}")
            lines.append(ln[:_MAX_HEADER_LINE])
    lines += ["$", "$ROAD_CRG_MODS", "$", "$ROAD_CRG",
              _line("reference_line_start_u", 0.0),
              _line("reference_line_end_u", (nu - 1) * du_m),
              _line("reference_line_increment", du_m),
              _line("long_section_v_right", float(v_m[0])),
              _line("long_section_v_left", float(v_m[-1])),
              _line("long_section_v_increment", float((v_m[-1] - v_m[0]) / (nv - 1))),
              _line("reference_line_start_x", 0.0),
              _line("reference_line_start_y", 0.0),
              _line("reference_line_start_phi", start_phi),
              _line("reference_line_end_phi", end_phi),
              _line("reference_line_start_z", 0.0),
              "$", "$KD_DEFINITION", "#:KRBI", "D:reference line phi,rad"]
    lines += [f"D:long section {k},m" for k in range(1, nv + 1)]
    lines += ["$", "$" * _MAX_HEADER_LINE]
    return ("\n".join(lines) + "\n").encode("ascii")


def _wrap(phi: np.ndarray) -> np.ndarray:
    return np.remainder(phi + np.pi, 2.0 * np.pi) - np.pi


def write_crg(path: str | os.PathLike[str], *, nu: int, du_m: float, v_m: np.ndarray,
              heading_rad: Callable[[float, float, int], np.ndarray],
              profile_m: Callable[[int, int], np.ndarray],
              max_curvature_1pm: float, comment: Iterable[str] = (),
              block: int = CRG_ROW_BLOCK) -> Path:
    """Write a ``KRBI`` CRG file of ``nu`` cross sections ``du_m`` apart.

    Parameters
    ----------
    nu, du_m:
        Number of cross sections and their spacing in m (u from 0).
    v_m:
        Lateral positions of the long sections in m, equidistant, ascending.
    heading_rad:
        ``heading_rad(u0, du, count)``: the reference-line heading in rad at
        ``u0 + k du`` (m), k = 0..count-1.
    profile_m:
        ``profile_m(start, count)``: the elevation in m of cross sections
        ``start .. start + count - 1``, the same on every long section.
    max_curvature_1pm:
        Largest |curvature| of the reference line, for OpenCRG's curvature
        check (centre of curvature off the road).
    comment:
        Lines of the ``$CT`` block (72 characters at most each).
    """
    v = np.asarray(v_m, dtype=np.float64)
    if v.ndim != 1 or v.size < 2 or np.any(np.diff(v) <= 0):
        raise OutputError("CRG long sections need at least 2 ascending lateral positions")
    if nu < 2 or not (math.isfinite(du_m) and du_m > 0):
        raise OutputError(f"a CRG grid needs >= 2 cross sections and du > 0, got {nu}, {du_m}")
    reach = max(abs(float(v[0])), abs(float(v[-1])))
    if max_curvature_1pm * reach >= 1.0:
        raise OutputError(
            f"the track's sharpest curvature {max_curvature_1pm:.4g} 1/m puts the centre of "
            f"curvature on a {2 * reach:g} m wide road, which OpenCRG rejects: use a narrower "
            "road (--width) or a lower curvature limit")
    # Without an end heading the C library takes 0 for the last half cross section.
    start_phi, end_phi = (float(np.float32(_wrap(heading_rad(u, du_m, 1))[0]))
                          for u in (0.5 * du_m, (nu - 1.5) * du_m))
    p = Path(path)
    nv = v.size
    written = 0
    with open(p, "wb") as out:
        out.write(_header(nu, du_m, v, start_phi, end_phi, comment))
        for start in range(0, nu, block):
            count = min(block, nu - start)
            rows = np.empty((count, nv + 1), dtype=">f4")
            rows[:, 0] = _wrap(heading_rad((start - 0.5) * du_m, du_m, count))
            if start == 0:
                rows[0, 0] = np.nan
            z = profile_m(start, count)
            if z.shape != (count,):
                raise OutputError(f"profile block has shape {z.shape}, expected ({count},)")
            rows[:, 1:] = z[:, None]
            out.write(rows.tobytes())
            written += rows.size
        pad = (-written) % _RECORD_FLOATS
        out.write(np.full(pad, np.nan, dtype=">f4").tobytes())
    return p


def ridden_profile_m(road: CrgRoad, name: str = "the road") -> tuple[float, np.ndarray]:
    """The long section a bike rides: the complete one (no NaN) nearest ``v = 0``.

    Returns its lateral position in m and its absolute elevation in m,
    shape (nu,). Raises :class:`replay.errors.ReplayError` if every long
    section has gaps.
    """
    lines = np.flatnonzero(road.complete_lines)
    if lines.size == 0:
        raise ReplayError(f"{name}: no long section without gaps to ride on")
    line = int(lines[np.argmin(np.abs(road.v_m[lines]))])
    return float(road.v_m[line]), road.elevation_m[:, line]

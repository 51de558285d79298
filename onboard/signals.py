"""Decoded signals in, uniform validated samples out.

The public face of signal input: the canonical quantities, the
:class:`UniformSignals` data model, the streaming :class:`Resampler` and
:func:`concat` (all defined in :mod:`onboard.resample` and re-exported here),
whole-file unit checks, and the decoded-signal CSV reader and writer
(docs/architecture.md §4.2 "Decoded-signal CSV").

Unit checks (:func:`check_units`, rules in :mod:`onboard.unit_checks`) look
at the raw values of a whole file, before any sample is rejected: a signal
in millimetres, degrees or km/h is refused with what to fix.

Reading a CSV never fails on a bad sample: it is rejected and counted (see
:mod:`onboard.resample` for the rules). It fails (``InputError`` from
:mod:`onboard.csvio`, ``SignalError`` here) on a missing file, an empty file,
no data rows, a cell that is not a number, missing columns, a unit that looks
wrong, and fewer than 2 valid samples of a canonical quantity. A ride that
never moves is valid: it is returned, and the caller reports "no motion"
(:attr:`UniformSignals.has_motion`).

Imports :mod:`onboard` modules below it: csvio, decoded_csv (the reader of
the rides a CSV holds), errors, resample, rides, unit_checks.
"""

from __future__ import annotations

from pathlib import Path

from onboard.csvio import write_csv_columns
from onboard.decoded_csv import CANONICAL_WITH_T_S, read_decoded_rides
from onboard.errors import SignalError
from onboard.resample import (
    CANONICAL,
    DEFAULT_MAX_GAP_S,
    GPS,
    GPS_MAX_GAP_S,
    LIMITS,
    OPTIONAL,
    REJECTION_REASONS,
    STANDSTILL_MPS,
    Resampler,
    UniformSignals,
    concat,
)
from onboard.rides import RIDE_GAP_S
from onboard.unit_checks import check_units

__all__ = [
    "CANONICAL",
    "CANONICAL_WITH_T_S",
    "DEFAULT_MAX_GAP_S",
    "GPS",
    "GPS_MAX_GAP_S",
    "LIMITS",
    "OPTIONAL",
    "REJECTION_REASONS",
    "STANDSTILL_MPS",
    "Resampler",
    "UniformSignals",
    "check_units",
    "concat",
    "read_decoded_csv",
    "write_decoded_csv",
]


def read_decoded_csv(
    path: str | Path,
    fs_hz: float = 200.0,
    max_gap_s: float = DEFAULT_MAX_GAP_S,
    gps_max_gap_s: float = GPS_MAX_GAP_S,
) -> UniformSignals:
    """Read a decoded-signal CSV of one ride and resample it onto ``t0 + k / fs_hz``.

    Parameters
    ----------
    path:
        CSV with header ``t_s,speed_mps,susp_front_m,susp_rear_m,lean_rad``
        (any order) and optionally the columns of :data:`OPTIONAL`; other
        columns are ignored. Times in s (or Unix time in ms, us, ns, which is
        converted), SI units as the names say.
    fs_hz:
        Output sample rate, Hz.
    max_gap_s:
        Longest interpolated interval between samples, s.
    gps_max_gap_s:
        The same for ``lat_deg``/``lon_deg``, whose empty cells mean "no fix".

    A file that holds several rides (no data for longer than
    :data:`onboard.rides.RIDE_GAP_S` between them) is an error here: read it
    with :func:`onboard.decoded_csv.read_decoded_rides`, which also resamples
    in bounded parts. The time rules are in that module's docstring.

    Raises
    ------
    InputError
        Missing or unreadable file, empty file, no data rows, a cell that is
        not a number (from :func:`onboard.csvio.read_csv_columns`).
    SignalError
        Missing columns, a unit that looks wrong (:func:`check_units`),
        fewer than 2 valid samples of a canonical quantity, several rides.
    """
    decoded = read_decoded_rides(path, fs_hz=fs_hz, max_gap_s=max_gap_s,
                                 gps_max_gap_s=gps_max_gap_s)
    if len(decoded.rides) > 1:
        raise SignalError(
            f"{path}: holds {len(decoded.rides)} rides (no data for more than {RIDE_GAP_S:g} s "
            "between them); read them one by one with onboard.decoded_csv.read_decoded_rides "
            "(onboard classify writes one classified log per ride)")
    return decoded.rides[0].signals()


def write_decoded_csv(path: str | Path, signals: UniformSignals) -> None:
    """Write uniform signals as a decoded-signal CSV (``t_s`` first, then canonical, then extra).

    Every grid row is written, NaN as ``nan``; values with 17 significant
    digits, so reading the file back at the same ``fs_hz`` gives the same
    samples bitwise (the NaN ones then count as rejected, and gaps are not
    recorded in the file).
    """
    columns = {"t_s": signals.t_s}
    columns |= {q: signals.channel(q) for q in CANONICAL}
    columns |= {q: signals.extra[q] for q in OPTIONAL if q in signals.extra}
    write_csv_columns(path, columns, fmt="%.17g")

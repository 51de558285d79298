"""The suffix table of CAN log formats and ``open_reader(path)``, as python-can's ``can.io``.

Every format python-can reads (``.asc`` with absolute time stamps, ``.blf``,
candump ``.log``, ``.trc``, python-can's ``.csv``, ``.mf4`` with the
``motoprofile[mf4]`` extra) and motoprofile's own ``.mcap`` recordings has a
reader in its own module, all behind one base
(:class:`onboard.can.logreader.FrameReader`: batches of frames, the buses
of a file, what was lost, compressed files):

=========  ==========================================  ===========================
suffix     format                                      reader
=========  ==========================================  ===========================
``.asc``   Vector ASC                                  :mod:`onboard.can.asc`
``.blf``   Vector BLF (numpy fast path)                :mod:`onboard.can.blf`
``.log``   candump                                     :mod:`onboard.can.candump`
``.trc``   PEAK TRC                                    :mod:`onboard.can.trc`
``.csv``   python-can CSV (told apart by its header)   :mod:`onboard.can.can_csv`
``.mf4``   ASAM MDF4 bus logging                       :mod:`onboard.can.mf4`
``.mcap``  motoprofile recording                       :mod:`onboard.can.mcap_format`
=========  ==========================================  ===========================

This module sits above them all and no format module imports it: a new
format is a module and a line in :data:`READERS`.

Imports the standard library, :mod:`onboard.compression`,
:mod:`onboard.errors` and the :mod:`onboard.can` format modules.
"""

from __future__ import annotations

from pathlib import Path

from onboard.can.asc import AscReader
from onboard.can.blf import FastBlfReader
from onboard.can.can_csv import CAN_CSV_HEADER, CanCsvReader, is_can_csv
from onboard.can.candump import CandumpReader
from onboard.can.logreader import FrameReader
from onboard.can.mcap_format import RecordingReader
from onboard.can.mf4 import Mf4Reader, is_bus_logging
from onboard.can.trc import TrcReader
from onboard.compression import split_suffix
from onboard.errors import InputError

__all__ = ["READERS", "is_can_log", "open_reader"]

#: Suffix -> reader class (lower-case suffixes).
READERS: dict[str, type[FrameReader]] = {
    ".asc": AscReader,
    ".blf": FastBlfReader,
    ".log": CandumpReader,
    ".trc": TrcReader,
    ".csv": CanCsvReader,
    ".mf4": Mf4Reader,
    ".mcap": RecordingReader,
}


def is_can_log(path: str | Path) -> bool:
    """Whether ``path`` is read as a CAN log (else: a decoded-signal CSV or MF4)."""
    suffix, _compression = split_suffix(path)
    if suffix == ".csv":
        return is_can_csv(path)
    if suffix == ".mf4":
        return is_bus_logging(path)
    return suffix in READERS


def open_reader(path: str | Path, batch_size: int = 65536,
                channel: str | None = None) -> FrameReader:
    """The reader for ``path``, chosen by its suffix (see :data:`READERS`); a
    compression suffix after it (``.gz .bz2 .xz .zst``) is read through.
    ``channel``: read only that bus (:mod:`onboard.can.logreader`)."""
    suffix, compression = split_suffix(path)
    try:
        cls = READERS[suffix]
    except KeyError:
        named = f"{suffix}{compression or ''}" or Path(path).name
        raise InputError(f"{path}: unknown CAN log format {named!r}; readable are "
                         f"{', '.join(sorted(READERS))}, each also compressed (.gz .bz2 .xz "
                         ".zst)") from None
    if cls is CanCsvReader and Path(path).is_file() and not is_can_csv(path):
        raise InputError(f"{path}: not a python-can CSV (its header does not start with "
                         f"{CAN_CSV_HEADER!r}); a decoded-signal CSV is read by "
                         "onboard classify directly")
    return cls(path, batch_size=batch_size, channel=channel)

"""python-can's CSV logs (``.csv`` of ``can.CSVWriter``), told apart from decoded-signal CSVs.

A ``.csv`` is a CAN log only if its header starts with
``timestamp,arbitration_id`` (:func:`is_can_csv`); otherwise it is a
decoded-signal CSV (:mod:`onboard.decoded_csv`). The format has no bus column.

Imports the standard library, python-can, :mod:`onboard.compression`,
:mod:`onboard.errors` and :mod:`onboard.can.textlog`.
"""

from __future__ import annotations

from pathlib import Path

import can

from onboard.can.textlog import TextLogReader
from onboard.compression import open_text
from onboard.errors import ConfigError

__all__ = ["CAN_CSV_HEADER", "CanCsvReader", "is_can_csv"]

#: First columns of python-can's CSV format (can.CSVWriter).
CAN_CSV_HEADER = "timestamp,arbitration_id"


class CanCsvReader(TextLogReader):
    format_name = "python-can CSV"
    reader_name = "CSVReader"
    has_channels = False

    def _complete(self, line: str, msg: can.Message) -> bool:
        # The data column is base64 (a cut one has a length that is no multiple of 4)
        # after the dlc column.
        data = line.rstrip().rpartition(",")[2]
        return len(data) % 4 == 0 and (msg.is_remote_frame or len(msg.data) == msg.dlc)


def is_can_csv(path: str | Path) -> bool:
    """Whether a .csv file (compressed or not) is in python-can's CSV format (by its header)."""
    try:
        text, _raw = open_text(path)
        try:
            first = text.readline(4096)
        finally:
            text.close()
    except (OSError, ConfigError):
        return False
    return first.strip().lstrip("\ufeff").startswith(CAN_CSV_HEADER)

"""candump logs (``.log``, ``candump -l``: ``(t) can0 123#1122``).

The bus label is the interface name (``can0``, ``can1``). A line carries no
DLC, so an unterminated last line cut between two data bytes still reads as
a (shorter) frame: such a line is never trusted and is reported as truncated.

Imports python-can and :mod:`onboard.can.textlog`.
"""

from __future__ import annotations

import can

from onboard.can.textlog import TextLogReader

__all__ = ["CandumpReader"]


class CandumpReader(TextLogReader):
    format_name = "candump log"
    reader_name = "CanutilsLogReader"

    def _complete(self, line: str, msg: can.Message) -> bool:
        # "(t) can0 123#1122" has no DLC: a line cut between two bytes reads as a
        # shorter frame, so an unterminated last line can never be trusted.
        return False


"""PEAK TRC logs (``.trc``); the bus label is the file's bus column, ``;`` starts a comment.

Imports :mod:`onboard.can.textlog`.
"""

from __future__ import annotations

from onboard.can.textlog import TextLogReader

__all__ = ["TrcReader"]


class TrcReader(TextLogReader):
    format_name = "PEAK TRC"
    reader_name = "TRCReader"

    def _no_frame_line(self, line: str) -> bool:
        return not line.strip() or line.lstrip().startswith(";")


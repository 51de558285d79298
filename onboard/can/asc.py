"""Vector ASC logs (``.asc``), read with absolute time stamps.

The file's ``date`` line plus each frame's offset gives Unix time (python-can's
``relative_timestamp=False``). Channels are numbered as the file and CANalyzer
count them (1 = "CAN 1"; python-can counts from 0). A complete ASC ends with
``End TriggerBlock``; without it the writer was cut off (``read/truncated``).

Imports :mod:`onboard.can.textlog`.
"""

from __future__ import annotations

from typing import Any, ClassVar

from onboard.can.textlog import TextLogReader

__all__ = ["AscReader"]


class AscReader(TextLogReader):
    format_name = "Vector ASC"
    reader_name = "ASCReader"

    def _label(self, channel: Any) -> str:
        # python-can counts ASC channels from 0; the file (and CANalyzer) from 1.
        return str(channel + 1) if isinstance(channel, int) else super()._label(channel)

    def _no_frame_line(self, line: str) -> bool:
        text = line.strip().lower()
        return not text or text.startswith(("//", "end triggerblock"))

    def _check_text_end(self, last_nonblank: str) -> None:
        # A complete ASC ends with "End TriggerBlock"; without it the writer was cut off.
        if not last_nonblank.strip().lower().startswith("end triggerblock"):
            self.counts["read/truncated"] = 1
            self.errors.append(f"{self.path.name}: truncated: no 'End TriggerBlock' line at "
                               "the end")
    # Absolute time stamps (the file's "date" line plus the offsets).
    reader_kwargs: ClassVar[dict[str, Any]] = {"relative_timestamp": False}


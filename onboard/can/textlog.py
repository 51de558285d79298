"""python-can's text log readers made to stream, skip a bad line and go on.

:class:`TextLogReader` is the base of the text formats (Vector ASC, candump
``.log``, PEAK TRC, python-can's CSV; one module each). It reads the file
line by line (compressed too), counts a line python-can cannot parse
(``read/bad_line``) and restarts python-can's reader behind the file's
header on the rest. A text log whose last line has no newline is kept when
that line is a complete frame (a writer that never adds the final newline)
and reported as truncated when it is cut inside; each format says what a
complete last line and a complete file look like (:meth:`TextLogReader._complete`,
:meth:`TextLogReader._check_text_end`).

Imports the standard library, python-can, :mod:`onboard.compression`,
:mod:`onboard.errors` and :mod:`onboard.can` modules below it (frames,
logreader).
"""

from __future__ import annotations

from collections.abc import Iterator
from itertools import islice
from typing import IO, Any

import can

from onboard.can.frames import FrameBatch
from onboard.can.logreader import PythonCanReader, describe
from onboard.compression import open_text
from onboard.errors import InputError, excerpt

__all__ = ["TextLogReader"]

#: Lines kept from before a log's first frame, to replay to a restarted reader.
_MAX_HEADER_LINES = 10_000


class _LineSource:
    """The lines of a text stream, numbered, read one at a time.

    An unterminated last line is held back (:attr:`held`), so the caller can
    judge whether it is a complete record. :attr:`pos` is the number of lines
    served (so ``pos`` is the 1-based number of the line served last).
    """

    def __init__(self, text: IO[str]) -> None:
        self._it = iter(text)
        self._next: str | None = next(self._it, None)
        self.pos = 0
        self.held: str | None = None
        self.last_nonblank = ""
        self.recording: list[str] | None = []

    @property
    def exhausted(self) -> bool:
        return self._next is None

    def next_line(self) -> str | None:
        cur = self._next
        if cur is None:
            return None
        self._next = next(self._it, None)
        if self._next is None and not cur.endswith(("\n", "\r")):
            self.held = cur
            if cur.strip():
                self.last_nonblank = cur
            return None
        self.pos += 1
        if cur.strip():
            self.last_nonblank = cur
        if self.recording is not None:
            self.recording.append(cur)
            if len(self.recording) > _MAX_HEADER_LINES:
                self.recording = None
        return cur


class _LineFeed:
    """What a python-can text reader iterates: ``header`` lines, then the source's."""

    def __init__(self, source: _LineSource, header: list[str]) -> None:
        self.source = source
        self._header = header
        self._hpos = 0
        self.closed = False

    def __iter__(self) -> _LineFeed:
        return self

    def __next__(self) -> str:
        if self._hpos < len(self._header):
            self._hpos += 1
            return self._header[self._hpos - 1]
        line = self.source.next_line()
        if line is None:
            raise StopIteration
        return line

    def __bool__(self) -> bool:
        return True

    def close(self) -> None:
        self.closed = True


class TextLogReader(PythonCanReader):
    """A python-can text reader that streams lines, skips those it cannot parse, goes on.

    python-can's text readers stop at the first bad line; this one counts
    it (``read/bad_line``), restarts the reader behind the file's header (the
    lines before the first frame: ASC's date, base and trigger block) on the
    rest of the stream, and keeps going. An unterminated last line is parsed
    on its own: kept if it is a complete frame (:meth:`_complete`), else
    dropped and reported as truncated (the writer was cut off).
    """

    def _batches(self) -> Iterator[FrameBatch]:
        text, raw = open_text(self.path)
        try:
            yield from self._stream(text)
        finally:
            text.close()
        self._stream_damage(raw, self._n_read)

    def _stream(self, text: IO[str]) -> Iterator[FrameBatch]:
        cls = getattr(can, self.reader_name)
        source = _LineSource(text)
        header: list[str] = []
        feed = _LineFeed(source, [])
        try:
            reader = cls(feed, **self.reader_kwargs)
        except Exception as exc:
            raise InputError(f"{self.path}: not a readable {self.format_name} file "
                             f"({describe(exc)})") from None
        self._n_read = 0
        bad: list[str] = []
        while True:
            it = iter(reader)
            messages: list[can.Message] = []
            try:
                while True:
                    messages = []
                    if source.recording is not None:
                        first = next(it, None)
                        if first is None:
                            break
                        # Every line served before the first frame is the header.
                        header[:] = source.recording[:-1]
                        source.recording = None
                        messages.append(first)
                    messages.extend(islice(it, self.batch_size - len(messages)))
                    if not messages:
                        break
                    self._n_read += len(messages)
                    yield self._frames(self._select(messages))
                    messages = []
                break
            except Exception as exc:  # a line python-can cannot parse: skip it
                if messages:
                    self._n_read += len(messages)
                    yield self._frames(self._select(messages))
                bad.append(f"line {source.pos}: {type(exc).__name__}")
                if source.recording:
                    source.recording.pop()  # the bad line is no header
                if source.exhausted:
                    break
                replay = header if source.recording is None else list(source.recording)
                feed = _LineFeed(source, replay)
                try:
                    reader = cls(feed, **self.reader_kwargs)
                except Exception:
                    break
        if source.held is not None:
            last = self._last_line(cls, header if source.recording is None
                                   else list(source.recording), source.held, source.pos + 1)
            if last:
                self._n_read += len(last)
                yield self._frames(self._select(last))
        else:
            self._check_text_end(source.last_nonblank)
        if bad:
            self.counts["read/bad_line"] = len(bad)
            self.errors.append(f"{self.path.name}: {len(bad)} line(s) could not be read as "
                               f"{self.format_name} and were skipped ({', '.join(bad[:3])}"
                               f"{', ...' if len(bad) > 3 else ''})")

    def _last_line(self, cls: Any, header: list[str], line: str,
                   number: int) -> list[can.Message]:
        """The frame of an unterminated last line, or [] (and why it was dropped)."""
        source = _LineSource(iter([line + "\n"]))  # type: ignore[arg-type]
        source.recording = None
        try:
            got = list(cls(_LineFeed(source, list(header)), **self.reader_kwargs))
        except Exception:
            got = None
        if got is not None and not got and self._no_frame_line(line):
            # A comment or a closing line (ASC's "End TriggerBlock") that only
            # lacks the newline.
            self._check_text_end(line)
            return []
        if got is not None and len(got) == 1 and self._complete(line, got[0]):
            return got
        self.counts["read/truncated"] = 1
        self.errors.append(f"{self.path.name}: truncated: the last line ({number}) is "
                           f"incomplete and was dropped: {excerpt(line.strip(), 60)}")
        return []

    def _complete(self, line: str, msg: can.Message) -> bool:
        """Whether an unterminated ``line`` that parsed to ``msg`` holds all of it.

        A cut line can still parse (``8 11 22 3`` reads 3 as the last byte):
        the frame must have as many data bytes as its DLC says, and its last
        data byte must stand as a whole two-digit token, as these writers print
        it; a remote frame has no data to cut.
        """
        if msg.is_remote_frame:
            return True
        if len(msg.data) != msg.dlc:
            return False
        if not msg.data:
            return True
        tokens = {t.upper() for t in line.split()}
        return f"{msg.data[-1]:02X}" in tokens

    def _no_frame_line(self, line: str) -> bool:
        """Whether ``line`` is meant to hold no frame (a comment: subclasses)."""
        return not line.strip()

    def _check_text_end(self, last_nonblank: str) -> None:
        """Format-specific check that the file ends as a complete file does (subclasses)."""


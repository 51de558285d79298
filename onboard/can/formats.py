"""CAN log files behind one reader base and a suffix table: ``open_reader(path)``.

Every format python-can reads (``.asc`` with absolute time stamps, ``.blf``,
candump ``.log``, ``.trc``, python-can's ``.csv``, ``.mf4`` with the
``motoprofile[mf4]`` extra) and motoprofile's own ``.mcap`` recordings yield
:class:`onboard.can.frames.FrameBatch` es from :meth:`FrameReader.batches`.
python-can's CSV is told apart from the decoded-signal CSV by its header
(:func:`is_can_csv`).

Compressed logs (``ride.blf.gz``, ``.bz2``, ``.xz``, ``.zst``; the format is
the suffix before it) are read through a decompressing stream
(:mod:`onboard.compression`), never unpacked to disk: text formats line by
line, BLF and MF4 (which need the whole file: BLF's fast path gathers it in
one pass, asammdf seeks) in memory. A damaged stream is read up to the damage
and counted as ``read/damaged_stream``.

Buses: ``channel`` selects one bus of a multi-bus log, named as the file
counts it: the number of a Vector ASC line or BLF object (1 = "CAN 1"), the
TRC bus column, the MDF ``BusChannel``, the candump interface name
(``can1``). Frames of other buses are left out (and counted per bus in
:attr:`FrameReader.channels`, which every reader fills, so a caller can say
which buses a file has).

Damaged files never crash and never pass silently: a reader stops at the
first record it cannot parse, keeps everything before it, and records what
happened in :attr:`FrameReader.errors` (text) and :attr:`FrameReader.counts`
(``read/<reason>``). A BLF whose header promises more objects or bytes than
the file holds is reported as truncated. A text log whose last line has no
newline is kept when that line is a complete frame (a writer that never adds
the final newline) and reported as truncated when it is cut inside. Every
message that quotes the file (or an exception about it) goes through
:func:`describe` and so quotes at most a short excerpt; what python-can
logs while reading (its TRC reader logs each line it skips, raw bytes
included) is collected
(:func:`onboard.can.quiet.capture_can_logs`) and counted, not printed.

Imports the standard library, python-can, numpy and :mod:`onboard.can`
modules below it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections import Counter
from collections.abc import Iterator
from itertools import islice
from operator import attrgetter
from pathlib import Path
from types import TracebackType
from typing import IO, Any, ClassVar, NoReturn

import can

from onboard.can.frames import FrameBatch, frames_from_messages
from onboard.can.quiet import capture_can_logs
from onboard.compression import (
    COMPRESSIONS,
    DamageTolerantStream,
    open_binary,
    open_text,
    split_suffix,
)
from onboard.errors import ConfigError, InputError, excerpt

__all__ = [
    "READERS",
    "FrameReader",
    "PythonCanReader",
    "RecordingReader",
    "describe",
    "is_can_csv",
    "is_can_log",
    "open_reader",
]

#: First columns of python-can's CSV format (can.CSVWriter).
_CAN_CSV_HEADER = "timestamp,arbitration_id"


def describe(exc: BaseException) -> str:
    """``Type: message`` of an exception for a one-line error, the message cut short
    (python-can and the MCAP library quote the bytes they failed on)."""
    return f"{type(exc).__name__}: {excerpt(str(exc), 100)}"


class FrameReader(ABC):
    """Base of all CAN log readers: batches of frames plus what went wrong.

    ``path``: the file (compressed or not); ``batch_size``: frames per batch;
    ``channel``: read only this bus (see the module docstring), None: all.
    :attr:`channels`: frames seen per bus label (all buses, selected or not).
    """

    format_name: ClassVar[str] = "CAN log"
    #: Whether frames carry a bus label that ``channel`` can select.
    has_channels: ClassVar[bool] = True

    def __init__(self, path: str | Path, batch_size: int = 65536,
                 channel: str | None = None) -> None:
        self.path = Path(path)
        self.batch_size = int(batch_size)
        self.channel = None if channel is None else str(channel)
        self.errors: list[str] = []
        self.counts: dict[str, int] = {}
        self.channels: Counter[str] = Counter()
        self._raw: DamageTolerantStream | None = None  # a compressed file's stream
        self.frames = 0
        if not self.path.is_file():
            raise InputError(f"{self.path}: no such file")
        self.compression = split_suffix(self.path)[1]
        if self.channel is not None and not self.has_channels:
            raise ConfigError(f"{self.path}: --channel {self.channel}: a {self.format_name} "
                              "holds one bus and no bus labels; leave --channel out")

    @property
    def compression_name(self) -> str:
        """``gzip``, ``bzip2``, ``xz``, ``zstd`` or "" (not compressed)."""
        return COMPRESSIONS.get(self.compression or "", "")

    def _open_binary(self) -> tuple[IO[bytes], DamageTolerantStream | None]:
        return open_binary(self.path)

    def _stream_damage(self, raw: DamageTolerantStream | None, frames: int) -> None:
        """Count a compressed stream that ended at damage."""
        if raw is None or raw.damage is None:
            return
        self.counts["read/damaged_stream"] = self.counts.get("read/damaged_stream", 0) + 1
        self.errors.append(
            f"{self.path.name}: the {self.compression_name} stream is damaged after "
            f"{raw.bytes_read} bytes ({describe(raw.damage)}); the {frames} frames before "
            "it are used")

    def _refuse(self, exc: BaseException) -> NoReturn:
        """The file cannot be opened as its format: say why in one line (a compressed
        stream damaged before the format's header: that; a missing package or option,
        the ConfigError that says what to install or change)."""
        if isinstance(exc, ConfigError):
            raise exc
        raw = getattr(self, "_raw", None)
        if raw is not None and raw.damage is not None:
            raise InputError(f"{self.path}: the {self.compression_name} stream is damaged after "
                             f"{raw.bytes_read} bytes ({describe(raw.damage)}), before a "
                             f"readable {self.format_name} header") from None
        raise InputError(f"{self.path}: not a readable {self.format_name} file "
                         f"({describe(exc)})") from None

    def _label(self, channel: Any) -> str:
        """The bus label of a python-can ``Message.channel`` as the file counts it."""
        return "" if channel is None else str(channel)

    def _select(self, messages: list[can.Message]) -> list[can.Message]:
        """Count the buses of ``messages`` and keep those of :attr:`channel`."""
        raw = list(map(_CHANNEL, messages))
        labels = {c: self._label(c) for c in dict.fromkeys(raw)}
        named = [labels[c] for c in raw]
        self.channels.update(named)
        if self.channel is None:
            return messages
        want = self.channel
        return [m for m, c in zip(messages, named, strict=True) if c == want]

    @abstractmethod
    def _batches(self) -> Iterator[FrameBatch]:
        """The batches of the file (subclasses)."""

    def batches(self) -> Iterator[FrameBatch]:
        """Read the file; afterwards :attr:`errors` and :attr:`counts` say what was lost."""
        with capture_can_logs() as logged:
            for batch in self._batches():
                self.frames += len(batch)
                yield batch
        if logged:
            # python-can skipped something and only logged it (TRC: unparsable lines).
            self.counts["read/skipped_by_reader"] = len(logged)
            self.errors.append(f"{self.path.name}: python-can's reader skipped {len(logged)} "
                               f"record(s) it could not parse (first: {logged[0]})")

    def _frames(self, messages: list[can.Message]) -> FrameBatch:
        """Columns of ``messages``; messages no CAN frame can be (an id beyond 29 bits,
        more than 64 data bytes, a time stamp that is no number: what a parser
        makes of damaged text) are dropped and counted as ``read/bad_frame``."""
        try:
            return frames_from_messages(messages)
        except (OverflowError, ValueError, TypeError):
            kept = [m for m in messages if _plausible(m)]
            key = "read/bad_frame"
            self.counts[key] = self.counts.get(key, 0) + len(messages) - len(kept)
            return frames_from_messages(kept)

    def _damaged(self, after: int, exc: BaseException, reason: str = "damaged_file") -> None:
        self.counts[f"read/{reason}"] = self.counts.get(f"read/{reason}", 0) + 1
        self.errors.append(
            f"{self.path.name}: stopped after {after} frames at data that cannot be read as "
            f"{self.format_name} ({describe(exc)}); the frames before it are used")

    def close(self) -> None:  # noqa: B027 - optional hook, a no-op for most readers
        """Release the file (readers close themselves when exhausted)."""

    def __enter__(self) -> FrameReader:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


_CHANNEL = attrgetter("channel")


def _plausible(m: can.Message) -> bool:
    try:
        return (isinstance(m.arbitration_id, int) and 0 <= m.arbitration_id <= 0x1FFFFFFF
                and len(m.data) <= 64 and isinstance(float(m.timestamp), float))
    except (TypeError, ValueError, OverflowError):
        return False


class PythonCanReader(FrameReader):
    """A python-can ``MessageReader`` behind the :class:`FrameReader` interface."""

    reader_name: ClassVar[str] = ""
    reader_kwargs: ClassVar[dict[str, Any]] = {}

    def _open(self) -> Any:
        if self.compression is None:
            return getattr(can, self.reader_name)(str(self.path), **self.reader_kwargs)
        stream, self._raw = self._open_binary()
        try:
            return getattr(can, self.reader_name)(stream, **self.reader_kwargs)
        except BaseException:
            stream.close()
            raise

    def _batches(self) -> Iterator[FrameBatch]:
        self._raw = None
        try:
            reader = self._open()
        except (ImportError, ModuleNotFoundError) as exc:
            raise ConfigError(f"{self.path}: reading {self.format_name} needs an optional "
                              f"package ({exc}); install it with "
                              "pip install 'motoprofile[mf4]'") from None
        except Exception as exc:  # python-can raises many types for a wrong file
            self._refuse(exc)
        messages: list[can.Message] = []
        n = 0
        it = iter(reader)
        try:
            try:
                while True:
                    # islice pulls a batch in C; on damage the messages already
                    # pulled into this batch are kept by the loop below.
                    messages = []
                    messages.extend(islice(it, self.batch_size))
                    if not messages:
                        break
                    n += len(messages)
                    yield self._frames(self._select(messages))
                    messages = []
            except Exception as exc:  # stop at the damage, keep what came before
                if self._raw is not None and self._raw.damage is not None:
                    pass  # the stream's damage, reported below
                else:
                    self._damaged(n + len(messages), exc)
                if messages:
                    n += len(messages)
                    yield self._frames(self._select(messages))
            self._stream_damage(self._raw, n)
            self._check_complete(reader, n)
        finally:
            try:
                reader.stop()
            except Exception:
                pass

    def _check_complete(self, reader: Any, n_frames: int) -> None:
        """Format-specific completeness checks after reading (subclasses)."""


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


class BlfReader(PythonCanReader):
    format_name = "Vector BLF"
    reader_name = "BLFReader"

    def _label(self, channel: Any) -> str:
        # python-can counts BLF channels from 0; the file (and CANalyzer) from 1.
        return str(channel + 1) if isinstance(channel, int) else super()._label(channel)

    def _uncompressed_size(self) -> int:
        raw = getattr(self, "_raw", None)
        return raw.bytes_read if raw is not None else self.path.stat().st_size

    def _check_complete(self, reader: Any, n_frames: int) -> None:
        if self.counts.get("read/damaged_stream"):
            return  # the stream's damage is the loss, already reported
        size = self._uncompressed_size()
        promised = int(getattr(reader, "file_size", 0) or 0)
        objects = int(getattr(reader, "object_count", 0) or 0)
        if promised and size < promised:
            self.counts["read/truncated"] = self.counts.get("read/truncated", 0) + 1
            self.errors.append(f"{self.path.name}: truncated: the header says {promised} bytes,"
                               f" the file has {size}; {n_frames} frames were read")
        elif not promised:
            self.errors.append(f"{self.path.name}: the writer never closed this file (no size"
                               f" in its header); {n_frames} frames were read")
        if objects and n_frames < objects and not (promised and size < promised):
            # Non-frame objects (e.g. status events) also count; report, not fail.
            self.errors.append(f"{self.path.name}: the header counts {objects} objects, "
                               f"{n_frames} CAN frames were read")


class CandumpReader(TextLogReader):
    format_name = "candump log"
    reader_name = "CanutilsLogReader"

    def _complete(self, line: str, msg: can.Message) -> bool:
        # "(t) can0 123#1122" has no DLC: a line cut between two bytes reads as a
        # shorter frame, so an unterminated last line can never be trusted.
        return False


class TrcReader(TextLogReader):
    format_name = "PEAK TRC"
    reader_name = "TRCReader"

    def _no_frame_line(self, line: str) -> bool:
        return not line.strip() or line.lstrip().startswith(";")


class CanCsvReader(TextLogReader):
    format_name = "python-can CSV"
    reader_name = "CSVReader"
    has_channels = False

    def _complete(self, line: str, msg: can.Message) -> bool:
        # The data column is base64 (a cut one has a length that is no multiple of 4)
        # after the dlc column.
        data = line.rstrip().rpartition(",")[2]
        return len(data) % 4 == 0 and (msg.is_remote_frame or len(msg.data) == msg.dlc)


class Mf4Reader(PythonCanReader):
    format_name = "ASAM MDF4"
    reader_name = "MF4Reader"


class RecordingReader(FrameReader):
    """motoprofile's own MCAP recordings (frames of ``/can/frames``)."""

    format_name = "motoprofile MCAP"
    has_channels = False

    def _batches(self) -> Iterator[FrameBatch]:
        from onboard.can.mcap_format import iter_recording_frames

        stream, raw = self._open_binary()
        try:
            magic = stream.peek(8)[:8] if hasattr(stream, "peek") else stream.read(8)
            if magic[:5] != b"\x89MCAP":
                self._raw = raw
                self._refuse(ValueError("wrong magic bytes"))
            if raw is None:
                stream.close()
                yield from iter_recording_frames(self.path, self.errors, self.counts,
                                                 self.batch_size)
                return
            n = 0
            for batch in iter_recording_frames(self.path, self.errors, self.counts,
                                               self.batch_size, stream=stream):
                n += len(batch)
                yield batch
            self._stream_damage(raw, n)
        finally:
            stream.close()


#: Suffix -> reader class (lower-case suffixes).
READERS: dict[str, type[FrameReader]] = {
    ".asc": AscReader,
    ".blf": BlfReader,
    ".log": CandumpReader,
    ".trc": TrcReader,
    ".csv": CanCsvReader,
    ".mf4": Mf4Reader,
    ".mcap": RecordingReader,
}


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
    return first.strip().lstrip("\ufeff").startswith(_CAN_CSV_HEADER)


def is_can_log(path: str | Path) -> bool:
    """Whether ``path`` is read as a CAN log (else: a decoded-signal CSV or MF4)."""
    suffix, _compression = split_suffix(path)
    if suffix == ".csv":
        return is_can_csv(path)
    if suffix == ".mf4":
        from onboard.can.mf4 import is_bus_logging

        return is_bus_logging(path)
    return suffix in READERS


def open_reader(path: str | Path, batch_size: int = 65536,
                channel: str | None = None) -> FrameReader:
    """The reader for ``path``, chosen by its suffix (see :data:`READERS`); a
    compression suffix after it (``.gz .bz2 .xz .zst``) is read through.
    ``channel``: read only that bus (module docstring)."""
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
                         f"{_CAN_CSV_HEADER!r}); a decoded-signal CSV is read by "
                         "onboard classify directly")
    return cls(path, batch_size=batch_size, channel=channel)


# The BLF fast path lives in its own module and subclasses BlfReader above;
# importing it last keeps the table in one place without an import cycle.
from onboard.can.blf import FastBlfReader  # noqa: E402

READERS[".blf"] = FastBlfReader

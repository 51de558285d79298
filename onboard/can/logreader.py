"""The base of every CAN log reader: batches of frames, and what went wrong reading them.

Every format (one module each, the suffix table in :mod:`onboard.can.formats`)
subclasses :class:`FrameReader` and yields
:class:`onboard.can.frames.FrameBatch` es from :meth:`FrameReader.batches`;
:class:`PythonCanReader` puts a python-can ``MessageReader`` behind it.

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
(``read/<reason>``). Every message that quotes the file (or an exception
about it) goes through :func:`describe` and so quotes at most a short
excerpt; what python-can logs while reading (its TRC reader logs each line
it skips, raw bytes included) is collected
(:func:`onboard.can.quiet.capture_can_logs`) and counted, not printed.

Imports the standard library, python-can, :mod:`onboard.compression`,
:mod:`onboard.errors` and :mod:`onboard.can` modules below it (frames, quiet).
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
from onboard.compression import COMPRESSIONS, DamageTolerantStream, open_binary, split_suffix
from onboard.errors import ConfigError, InputError, excerpt

__all__ = ["FrameReader", "PythonCanReader", "describe"]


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


"""Vector BLF logs (``.blf``): python-can's reader, and a fast one for classic CAN frames.

:class:`BlfReader` is python-can's ``BLFReader`` behind
:class:`onboard.can.logreader.FrameReader`: channels numbered as the file
counts them (1 = "CAN 1"), and a header that promises more bytes than the
file holds reported as truncated.

python-can's ``BLFReader`` builds one ``can.Message`` per frame, which costs
more than decoding and classifying the frame. :class:`FastBlfReader` (the
reader of the suffix table) walks
the same objects (``LOG_CONTAINER`` with zlib or no compression, holding
``CAN_MESSAGE``/``CAN_MESSAGE2`` objects) and gathers the fields with numpy,
giving the same frames and time stamps (bitwise: ``ts / 1e9`` or
``ts / 1e5`` plus the file's start time, as python-can computes them). A
file with any other object (CAN FD, error frames, ...) is read by
python-can's reader instead, so nothing is lost; damage is reported like
every reader in :mod:`onboard.can.logreader`.

Layouts (Vector BLF, little-endian): object base header ``"LOBJ"``,
header size (uint16), header version (uint16), object size (uint32), object
type (uint32); header v1/v2 add flags (uint32: 1 = 10 us, 2 = 1 ns units)
and the object time stamp (uint64) 8 bytes after the base header; a CAN
message body is channel (uint16), flags (uint8, 0x80 = remote), DLC
(uint8), id (uint32, bit 31 = extended), 8 data bytes.

Imports the standard library, numpy, python-can (file header only) and
:mod:`onboard.can` modules below it (frames, logreader).
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Iterator
from typing import Any

import numpy as np

from onboard.can.frames import FLAG_REMOTE, FrameBatch
from onboard.can.logreader import PythonCanReader

__all__ = ["BlfReader", "FastBlfReader"]

_BASE = struct.Struct("<4sHHLL")
_CONTAINER = struct.Struct("<H6xL4x")
_LOG_CONTAINER = 10
#: Most bytes one container may inflate to (python-can writes 128 KiB ones).
_MAX_CONTAINER_BYTES = 64 * 2**20
_CAN_TYPES = (1, 86)  # CAN_MESSAGE, CAN_MESSAGE2


class BlfReader(PythonCanReader):
    """python-can's ``BLFReader``: every object type, one ``can.Message`` at a time."""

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



class _Unsupported(Exception):
    """An object type the fast path does not gather."""


class FastBlfReader(BlfReader):
    """BLF reader with a numpy fast path for classic CAN frames."""

    def _batches(self) -> Iterator[FrameBatch]:
        self._raw = None
        try:
            head = self._open()
        except Exception as exc:  # python-can raises several types for a wrong file
            self._refuse(exc)
        try:
            start_s = float(head.start_timestamp)
            raw = head.file.read()
        finally:
            head.stop()
        try:
            stream, damage = self._containers(raw)
            offsets, types = self._objects(stream)
            if any(t not in _CAN_TYPES for t in set(types.tolist())):
                raise _Unsupported
        except _Unsupported:
            yield from super()._batches()  # python-can's reader, one message at a time
            return
        del raw
        if self._raw is not None and self._raw.damage is not None:
            self._stream_damage(self._raw, int(offsets.size))
        elif damage is not None:
            self._damaged(int(offsets.size), damage)
        batch, labels = _gather(stream, offsets, start_s)
        del stream
        for value, n in zip(*np.unique(labels, return_counts=True), strict=True):
            self.channels[str(int(value))] += int(n)
        if self.channel is not None:
            want = int(self.channel) if self.channel.isdigit() else -1
            batch = batch.select(labels == want)
        for k in range(0, len(batch), self.batch_size):
            yield batch.select(np.arange(k, min(k + self.batch_size, len(batch))))
        self._check_complete(head, int(offsets.size))

    @staticmethod
    def _containers(raw: bytes) -> tuple[bytes, Exception | None]:
        """The concatenated payload of every container, and what stopped the walk."""
        parts: list[bytes] = []
        pos = 0
        n = len(raw)
        while pos + _BASE.size <= n:
            sig, _hs, _hv, size, kind = _BASE.unpack_from(raw, pos)
            if sig != b"LOBJ" or size < _BASE.size:
                return b"".join(parts), ValueError(f"no object header at byte {pos}")
            if kind != _LOG_CONTAINER:
                raise _Unsupported
            body = raw[pos + _BASE.size + _CONTAINER.size: pos + size]
            method, _ = _CONTAINER.unpack_from(raw, pos + _BASE.size)
            if method == 0:
                parts.append(body)
            elif method == 2:
                # decompressobj keeps what a torn last container still holds.
                try:
                    # Bounded: a damaged container cannot inflate without limit.
                    parts.append(zlib.decompressobj().decompress(body, _MAX_CONTAINER_BYTES))
                except zlib.error as exc:
                    return b"".join(parts), exc
            else:
                raise _Unsupported
            if pos + size > n:
                return b"".join(parts), EOFError("the last container is cut off")
            pos += size + size % 4
        return b"".join(parts), None

    @staticmethod
    def _objects(stream: bytes) -> tuple[np.ndarray, np.ndarray]:
        """Offsets and types of the complete objects in the container payload."""
        offsets: list[int] = []
        types: list[int] = []
        unpack = _BASE.unpack_from
        pos = 0
        n = len(stream)
        find = stream.find
        while pos + _BASE.size <= n:
            if stream[pos:pos + 4] != b"LOBJ":
                nxt = find(b"LOBJ", pos, pos + 8)  # padding between objects
                if nxt < 0:
                    break
                pos = nxt
                if pos + _BASE.size > n:
                    break
            _sig, hs, hv, size, kind = unpack(stream, pos)
            if pos + size > n or size < 48:
                if pos + size > n:
                    break
                raise _Unsupported
            if hv not in (1, 2) or hs < 32 or hs + 16 > size:
                raise _Unsupported  # python-can's reader judges (and reports) odd objects
            offsets.append(pos)
            types.append(kind)
            pos += size
        return np.array(offsets, np.int64), np.array(types, np.int64)


def _gather(stream: bytes, offsets: np.ndarray, start_s: float
            ) -> tuple[FrameBatch, np.ndarray]:
    """Frame columns from CAN message objects at ``offsets``, and each frame's
    channel as the file counts it (1 = CAN 1)."""
    buf = np.frombuffer(stream, np.uint8)
    n = offsets.size
    header = buf[offsets[:, None] + np.arange(4, 6)[None, :]].copy().view("<u2")[:, 0]
    body = offsets + header.astype(np.int64)

    def field(at: np.ndarray, width: int, dtype: str) -> np.ndarray:
        return buf[at[:, None] + np.arange(width)[None, :]].copy().view(dtype)[:, 0]

    unit = field(offsets + 16, 4, "<u4")
    channel = field(body, 2, "<u2")
    ts = field(offsets + 24, 8, "<u8")
    # Division by an exact power of ten is correctly rounded, like python-can's Decimal.
    t_s = np.where(unit == 1, ts / 1e5, ts / 1e9) + start_s
    flags = buf[body + 2]
    dlc = buf[body + 3]
    can_id = field(body + 4, 4, "<u4")
    data = buf[(body + 8)[:, None] + np.arange(8)[None, :]].copy()
    length = np.minimum(dlc, 8).astype(np.uint8)
    data[np.arange(8)[None, :] >= length[:, None]] = 0
    remote = (flags & 0x80) != 0
    return FrameBatch(t_s.astype(np.float64), (can_id & 0x1FFFFFFF).astype(np.uint32),
                      (can_id & 0x80000000) != 0, length, data,
                      np.where(remote, FLAG_REMOTE, 0).astype(np.uint8)[:n]), channel

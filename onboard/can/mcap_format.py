"""motoprofile's MCAP recordings: schemas, a crash-safe recorder and a recovering reader.

A recording is a set of MCAP files (https://mcap.dev) written by
:class:`McapRecorder`, profile ``motoprofile``, zstd-compressed chunks.
Topics, all ``log_time`` in ns of Unix time:

``/can/frames``
    Every received CAN frame, one MCAP message each, ``message_encoding``
    ``cdr`` with the ``ros2msg`` schema :data:`CAN_FRAME_SCHEMA` (shaped like
    ROS ``can_msgs/Frame``, but ``data`` is a sequence so CAN FD fits). CDR
    little-endian layout after the 4-byte encapsulation header
    ``00 01 00 00``: int32 ``stamp.sec`` @0, uint32 ``stamp.nanosec`` @4,
    uint32 ``id`` @8, bool ``is_extended`` @12, ``is_rtr`` @13, ``is_error``
    @14, ``is_fd`` @15, uint8 ``dlc`` (data length in bytes) @16, uint32
    sequence length @20, the data bytes @24.
``/signals``
    The resampled quantities, one JSON message per sample time (``log_time``
    that time): ``{"speed_mps": ..., "susp_front_m": ..., "susp_rear_m": ...,
    "lean_rad": ..., <optional quantities>}``, SI units, a missing value as
    null; schema ``motoprofile.signal-sample/1`` (:func:`signal_schema`),
    which names every quantity as a number, so Foxglove's Plot panel plots
    ``/signals.speed_mps`` and the others directly (:func:`signal_samples`
    makes the messages; the live view of ``onboard run --foxglove`` sends
    the same).
``/classes``
    One JSON message per classified second (the classified log's record:
    ``t_s`` from the ride start, ``distance_m``, ``speed_mps``, ``class``,
    ``reason``, ``curvature_1pm``; plus ``ride_start``).
``/curves``
    One JSON message per detected curve (the classified log's curve fields).
``/gps``
    ``foxglove.LocationFix`` (JSON) for every position fix.

Crash safety: the recorder closes the open chunk and calls ``fsync`` at
least every ``flush_s`` seconds of wall time, so a power cut or ``kill -9``
loses at most that much; a file is rotated (finished, with its summary, and
a new one begun) at ``max_bytes`` or ``max_s`` of recorded time. A restart
never appends to an old file: each file name carries its start time and a
sequence number. :func:`read_recording` reads complete files and recovers
every message before the first damaged record of a truncated one, and says
what it lost. :class:`RecordingReader` puts the frames of a recording behind
:class:`onboard.can.logreader.FrameReader` (the ``.mcap`` entry of the suffix
table, compressed too).

Imports the standard library, numpy, ``mcap``, :mod:`onboard.can` modules
above it (frames, logreader) and :mod:`onboard.resample` (the names of the
quantities).
"""

from __future__ import annotations

import json
import math
import os
import struct
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import IO, Any, BinaryIO

import numpy as np

from onboard.can.frames import FLAG_ERROR, FLAG_FD, FLAG_REMOTE, FrameBatch, empty_batch
from onboard.can.logreader import FrameReader
from onboard.errors import ConfigError, InputError, excerpt

__all__ = [
    "CAN_FRAME_SCHEMA",
    "CAN_FRAME_SCHEMA_NAME",
    "JSON_SCHEMAS",
    "LOCATION_FIX_SCHEMA",
    "PROFILE",
    "TOPIC_CLASSES",
    "TOPIC_CURVES",
    "TOPIC_FRAMES",
    "TOPIC_GPS",
    "TOPIC_SIGNALS",
    "McapRecorder",
    "Recording",
    "RecordingReader",
    "decode_can_frame",
    "encode_can_frame",
    "iter_recording_frames",
    "read_recording",
    "signal_samples",
    "signal_schema",
]

PROFILE = "motoprofile"
TOPIC_FRAMES = "/can/frames"
TOPIC_SIGNALS = "/signals"
TOPIC_CLASSES = "/classes"
TOPIC_CURVES = "/curves"
TOPIC_GPS = "/gps"

CAN_FRAME_SCHEMA_NAME = "motoprofile_msgs/msg/CanFrame"
CAN_FRAME_SCHEMA = """\
# motoprofile raw CAN frame (schema motoprofile.can-frame/1), shaped like can_msgs/Frame.
builtin_interfaces/Time stamp  # bus time stamp, Unix time
uint32 id                      # arbitration id, 11 or 29 bit
bool is_extended               # 29-bit identifier
bool is_rtr                    # remote frame
bool is_error                  # error frame
bool is_fd                     # CAN FD frame
uint8 dlc                      # data length in bytes (0..64)
uint8[] data                   # payload, dlc bytes
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"""

LOCATION_FIX_SCHEMA: dict[str, Any] = {
    "title": "foxglove.LocationFix",
    "description": "A navigation satellite fix for any Global Navigation Satellite System",
    "type": "object",
    "properties": {
        "timestamp": {"type": "object", "title": "time",
                      "properties": {"sec": {"type": "integer", "minimum": 0},
                                     "nsec": {"type": "integer", "minimum": 0,
                                              "maximum": 999999999}}},
        "frame_id": {"type": "string"},
        "latitude": {"type": "number", "description": "Latitude in degrees"},
        "longitude": {"type": "number", "description": "Longitude in degrees"},
        "altitude": {"type": "number", "description": "Altitude in metres"},
        "position_covariance": {"type": "array", "items": {"type": "number"},
                                "minItems": 9, "maxItems": 9},
        "position_covariance_type": {"type": "integer", "minimum": 0, "maximum": 3},
    },
}

def signal_schema(quantities: Sequence[str] = ()) -> dict[str, Any]:
    """The JSON schema of one ``/signals`` message: every canonical quantity (and those
    of ``quantities``) a number in SI units or null."""
    from onboard.resample import CANONICAL, OPTIONAL

    names = dict.fromkeys((*CANONICAL, *OPTIONAL, *quantities))
    return {"type": "object",
            "description": "the resampled quantities at one sample time, SI units (the "
                           "unit is the name's suffix: _mps, _m, _rad, _deg, _n)",
            "properties": {q: {"type": ["number", "null"]} for q in names}}


def signal_samples(t0_s: float, fs_hz: float, channels: Mapping[str, np.ndarray]
                   ) -> Iterator[tuple[int, dict[str, float | None]]]:
    """``(log_time ns, message)`` of every sample of a chunk of resampled quantities
    starting at ``t0_s`` (Unix s): one ``/signals`` message per sample time."""
    names = list(channels)
    if not names:
        return
    columns = [[None if not math.isfinite(v) else v
                for v in np.asarray(channels[q], dtype=np.float64).tolist()] for q in names]
    whole = math.floor(t0_s)  # t0_s * 1e9 as a float would be 256 ns coarse
    t_ns0 = whole * _NS + round((t0_s - whole) * 1e9)
    for k, row in enumerate(zip(*columns, strict=True)):
        yield t_ns0 + round(k * 1e9 / fs_hz), dict(zip(names, row, strict=True))


#: Topic -> (schema name, JSON schema) of the JSON topics (also the live view's).
JSON_SCHEMAS: dict[str, tuple[str, dict[str, Any]]] = {
    TOPIC_SIGNALS: ("motoprofile.signal-sample/1", signal_schema()),
    TOPIC_CLASSES: ("motoprofile.second/1", {
        "type": "object", "description": "one classified second of a ride",
        "properties": {"t_s": {"type": "number"}, "class": {"type": ["string", "null"]},
                       "speed_mps": {"type": ["number", "null"]}}}),
    TOPIC_CURVES: ("motoprofile.curve/1", {
        "type": "object", "description": "one detected curve"}),
    TOPIC_GPS: ("foxglove.LocationFix", LOCATION_FIX_SCHEMA),
}

_HEADER = b"\x00\x01\x00\x00"
_FIXED = struct.Struct("<iIIBBBBBxxxI")  # 24 bytes after the encapsulation header
_PREFIXED = struct.Struct("<4siIIBBBBBxxxI")  # the same with the header in front
_NS = 1_000_000_000


def _split_ns(t_ns: int) -> tuple[int, int]:
    sec, nsec = divmod(t_ns, _NS)
    # int32 seconds (ROS builtin_interfaces/Time); log_time carries the full value.
    return max(min(sec, 2**31 - 1), -(2**31)), nsec


def encode_can_frame(t_ns: int, arbitration_id: int, data: bytes, *, extended: bool,
                     remote: bool = False, error: bool = False, fd: bool = False) -> bytes:
    """CDR bytes of one frame (see the module docstring for the layout)."""
    sec, nsec = _split_ns(t_ns)
    return _HEADER + _FIXED.pack(sec, nsec, arbitration_id, extended, remote, error, fd,
                                 len(data), len(data)) + data


def decode_can_frame(payload: bytes) -> tuple[int, int, bool, bool, bool, bool, bytes]:
    """``(stamp_ns, id, is_extended, is_rtr, is_error, is_fd, data)`` of a CDR frame.

    Raises ``ValueError`` for a payload that is not a CAN frame of this schema.
    """
    if len(payload) < 4 + _FIXED.size or payload[:2] != _HEADER[:2]:
        raise ValueError("not a CDR little-endian CanFrame")
    sec, nsec, fid, ext, rtr, err, fd, dlc, n = _FIXED.unpack_from(payload, 4)
    data = payload[4 + _FIXED.size: 4 + _FIXED.size + n]
    if len(data) != n or n > 64 or dlc != n:
        raise ValueError("CanFrame data length does not match its header")
    return sec * _NS + nsec, fid, bool(ext), bool(rtr), bool(err), bool(fd), data


def _json_default(x: Any) -> Any:
    if isinstance(x, np.ndarray):
        return [None if not math.isfinite(v) else v for v in x.tolist()]
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


def _clean(doc: Any) -> Any:
    """NaN/inf to null, recursively (JSON has no NaN)."""
    if isinstance(doc, float):
        return doc if math.isfinite(doc) else None
    if isinstance(doc, Mapping):
        return {k: _clean(v) for k, v in doc.items()}
    if isinstance(doc, list | tuple):
        return [_clean(v) for v in doc]
    return doc


class McapRecorder:
    """Write a recording as rotated, regularly fsync'd MCAP files in ``directory``.

    Parameters
    ----------
    directory:
        Where the files go (created if missing).
    prefix:
        File name prefix; files are ``<prefix>-<UTC start>-<seq>.mcap``.
    max_bytes, max_s:
        Rotate after this many bytes, or this many seconds of recorded (bus)
        time, whichever comes first.
    flush_s:
        Close the open chunk and fsync at least this often (wall-clock s).
    chunk_bytes:
        Target uncompressed chunk size.
    clock:
        Wall clock for the flush interval (injectable for tests).
    path:
        Write exactly this one file instead (no rotation; ``directory`` is
        its parent).
    """

    def __init__(self, directory: str | Path | None = None, *, prefix: str = "ride",
                 max_bytes: int = 256 * 2**20, max_s: float = 3600.0, flush_s: float = 2.0,
                 chunk_bytes: int = 512 * 2**10,
                 clock: Callable[[], float] = time.monotonic,
                 path: str | Path | None = None) -> None:
        if max_bytes <= 0 or not max_s > 0 or not flush_s > 0:
            raise ConfigError("max_bytes, max_s and flush_s must be positive")
        if (directory is None) == (path is None):
            raise ConfigError("give the recorder either a directory or one file path")
        self._fixed = Path(path) if path is not None else None
        if self._fixed is not None:
            max_bytes, max_s = 2**62, math.inf
        self.directory = self._fixed.parent if self._fixed is not None else Path(str(directory))
        self.directory.mkdir(parents=True, exist_ok=True)
        self.prefix = prefix
        self.max_bytes = int(max_bytes)
        self.max_s = float(max_s)
        self.flush_s = float(flush_s)
        self.chunk_bytes = int(chunk_bytes)
        self._clock = clock
        self.files: list[Path] = []
        self.frames_written = 0
        self._writer: Any = None
        self._stream: BinaryIO | None = None
        self._channels: dict[str, int] = {}
        self._first_ns: int | None = None
        self._last_flush = clock()
        self._seq = 0

    # -- file handling ---------------------------------------------------------------
    def _open(self, t_ns: int) -> None:
        from mcap.writer import CompressionType, Writer

        stamp = datetime.fromtimestamp(t_ns / _NS, tz=UTC).strftime("%Y%m%dT%H%M%SZ")
        if self._fixed is not None:
            if self.files:
                raise ConfigError(f"{self._fixed}: a single-file recording cannot be reopened")
            path = self._fixed
            self._stream = open(path, "wb")
        else:
            while True:
                self._seq += 1
                path = self.directory / f"{self.prefix}-{stamp}-{self._seq:04d}.mcap"
                if not path.exists():
                    break
            self._stream = open(path, "xb")
        self._writer = Writer(self._stream, chunk_size=self.chunk_bytes,
                              compression=CompressionType.ZSTD)
        self._writer.start(profile=PROFILE, library="motoprofile")
        sid = self._writer.register_schema(CAN_FRAME_SCHEMA_NAME, "ros2msg",
                                           CAN_FRAME_SCHEMA.encode())
        self._channels = {TOPIC_FRAMES: self._writer.register_channel(
            TOPIC_FRAMES, "cdr", sid, {"schema": "motoprofile.can-frame/1"})}
        for topic, (name, schema) in JSON_SCHEMAS.items():
            jid = self._writer.register_schema(name, "jsonschema", json.dumps(schema).encode())
            self._channels[topic] = self._writer.register_channel(topic, "json", jid)
        self._first_ns = t_ns
        self.files.append(path)
        self._sync()

    def _sync(self) -> None:
        if self._writer is None or self._stream is None:
            return
        self._writer.flush()
        os.fsync(self._stream.fileno())
        self._last_flush = self._clock()

    def _close(self) -> None:
        if self._writer is not None and self._stream is not None:
            self._writer.finish()
            self._stream.flush()
            os.fsync(self._stream.fileno())
            self._stream.close()
        self._writer = None
        self._stream = None

    def _ready(self, t_ns: int) -> None:
        """Open, rotate or flush as due before writing at bus time ``t_ns``."""
        if self._writer is None:
            self._open(t_ns)
            return
        if self._stream is None or self._first_ns is None:
            raise RuntimeError("recorder state lost its stream")  # a bug, not bad input
        if (self._stream.tell() >= self.max_bytes
                or (t_ns - self._first_ns) / _NS >= self.max_s):
            self._close()
            self._open(t_ns)

    def _after_write(self) -> None:
        if self._clock() - self._last_flush >= self.flush_s:
            self._sync()

    @property
    def current_file(self) -> Path | None:
        """The file being written, if any."""
        return self.files[-1] if self._writer is not None else None

    # -- listener interface ----------------------------------------------------------
    def on_frames(self, batch: FrameBatch) -> None:
        """Record raw frames."""
        n = len(batch)
        if not n:
            return
        t_arr = np.round(batch.t_s * 1e9).astype(np.int64)
        sec_arr = np.clip(t_arr // _NS, -(2**31), 2**31 - 1)
        t_ns = t_arr.tolist()
        secs = sec_arr.tolist()
        nsecs = (t_arr - (t_arr // _NS) * _NS).tolist()
        ids = batch.arbitration_id.tolist()
        ext = batch.is_extended.tolist()
        f = batch.flags
        rtr = ((f & FLAG_REMOTE) != 0).tolist()
        err = ((f & FLAG_ERROR) != 0).tolist()
        fd = ((f & FLAG_FD) != 0).tolist()
        dlc = batch.dlc.tolist()
        rows = batch.data.tobytes()
        width = batch.data.shape[1]
        self._ready(t_ns[0])
        w = self._writer
        cid = self._channels[TOPIC_FRAMES]
        pack = _PREFIXED.pack
        for i in range(n):
            t = t_ns[i]
            # Rotation is checked every 1024 frames (and by time on every frame).
            if (self._first_ns is not None and (t - self._first_ns) / _NS >= self.max_s) or (
                    i & 1023 == 1023):
                self._ready(t)
                w = self._writer
                cid = self._channels[TOPIC_FRAMES]
            k = dlc[i]
            start = i * width
            w.add_message(cid, t, pack(_HEADER, secs[i], nsecs[i], ids[i], ext[i], rtr[i],
                                       err[i], fd[i], k, k) + rows[start:start + k], t)
        self.frames_written += n
        self._after_write()

    def _json(self, topic: str, t_ns: int, doc: Any) -> None:
        self._ready(t_ns)
        data = json.dumps(_clean(doc), default=_json_default, allow_nan=False).encode()
        self._writer.add_message(self._channels[topic], t_ns, data, t_ns)
        self._after_write()

    def on_signals(self, t0_s: float, fs_hz: float, channels: Mapping[str, np.ndarray]) -> None:
        """Record a chunk of resampled quantities starting at ``t0_s`` (Unix s): one
        ``/signals`` message per sample time (:func:`signal_samples`)."""
        for t_ns, doc in signal_samples(t0_s, fs_hz, channels):
            self._ready(t_ns)
            data = json.dumps(doc, allow_nan=False, separators=(",", ":")).encode()
            self._writer.add_message(self._channels[TOPIC_SIGNALS], t_ns, data, t_ns)
        self._after_write()

    def on_second(self, ride_start_s: float, record: Mapping[str, Any]) -> None:
        """Record one classified second (``record`` as in the classified log)."""
        t = ride_start_s + float(record["t_s"])
        self._json(TOPIC_CLASSES, round(t * 1e9),
                   {**record, "ride_start": datetime.fromtimestamp(ride_start_s, tz=UTC)
                    .isoformat().replace("+00:00", "Z")})

    def on_curve(self, ride_start_s: float, curve: Mapping[str, Any]) -> None:
        """Record one curve (its classified-log fields; ``start_s`` from the ride start)."""
        t = ride_start_s + float(curve.get("start_s", 0.0))
        self._json(TOPIC_CURVES, round(t * 1e9), dict(curve))

    def on_gps(self, t_s: float, lat_deg: float, lon_deg: float) -> None:
        """Record a position fix as ``foxglove.LocationFix``."""
        t_ns = round(t_s * 1e9)
        sec, nsec = divmod(t_ns, _NS)
        self._json(TOPIC_GPS, t_ns, {
            "timestamp": {"sec": sec, "nsec": nsec}, "frame_id": "gnss",
            "latitude": lat_deg, "longitude": lon_deg, "altitude": 0.0,
            "position_covariance": [0.0] * 9, "position_covariance_type": 0})

    def flush(self) -> None:
        """Close the open chunk and fsync now."""
        self._sync()

    def flush_if_due(self) -> None:
        """Flush if ``flush_s`` has passed since the last flush (call it when idle)."""
        if self._writer is not None and self._clock() - self._last_flush >= self.flush_s:
            self._sync()

    def stop(self) -> None:
        """Finish the current file (summary written); the recorder can go on later."""
        self._close()


@dataclass
class Recording:
    """What :func:`read_recording` recovered from one or more files."""

    frames: FrameBatch
    json_messages: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    errors: list[str] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)
    last_log_time_s: float | None = None


def _iter_records(path: Path, errors: list[str], counts: dict[str, int],
                  stream: IO[bytes] | None = None) -> Iterator[tuple[str, int, bytes]]:
    """(topic, log_time ns, data) of every message that can be read, in file order.

    ``stream``: read this (e.g. a decompressing stream of ``path``) instead of
    opening ``path``."""
    from mcap.reader import NonSeekingReader

    try:
        fh = open(path, "rb") if stream is None else stream
    except OSError as exc:
        raise InputError(f"{path}: cannot open ({exc.strerror})") from None
    n = 0
    try:
        # No record is larger than the file: a damaged length field cannot
        # make the reader allocate more than the data (a compressed file:
        # than 64 times its size, far above what MCAP's zstd chunks inflate to).
        size = max(path.stat().st_size * (1 if stream is None else 64), 1)
        reader = NonSeekingReader(fh, record_size_limit=min(size, 1 << 30))
        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            n += 1
            yield channel.topic, message.log_time, message.data
    except Exception as exc:  # the mcap reader raises many types for damaged files
        counts["read/damaged_file"] = counts.get("read/damaged_file", 0) + 1
        errors.append(f"{path.name}: stopped after {n} messages at damaged or truncated data"
                      f" ({type(exc).__name__}: {excerpt(str(exc), 100)}); everything before "
                      "it is used")
    finally:
        fh.close()


class _FrameCollector:
    """Gathers CDR frame payloads into :class:`FrameBatch` columns."""

    def __init__(self, counts: dict[str, int]) -> None:
        self.counts = counts
        self.width = 8
        self._reset()

    def _reset(self) -> None:
        self.t: list[int] = []
        self.ids: list[int] = []
        self.ext: list[bool] = []
        self.dlc: list[int] = []
        self.flags: list[int] = []
        self.data = bytearray()

    def __len__(self) -> int:
        return len(self.t)

    def add(self, log_ns: int, payload: bytes) -> FrameBatch | None:
        """Take one payload; returns a finished batch when the data width must grow."""
        try:
            if len(payload) < 28 or payload[:2] != _HEADER[:2]:
                raise ValueError
            _s, _ns, fid, e, rtr, err, fd, _k, n = _FIXED.unpack_from(payload, 4)
            body = payload[28:28 + n]
            if len(body) != n or n > 64:
                raise ValueError
        except (ValueError, struct.error):
            self.counts["read/bad_frame_record"] = self.counts.get("read/bad_frame_record",
                                                                   0) + 1
            return None
        out = None
        if n > self.width:
            out = self.take() if self.t else None
            self.width = 64
        self.t.append(log_ns)
        self.ids.append(fid)
        self.ext.append(bool(e))
        self.dlc.append(n)
        self.flags.append((FLAG_ERROR if err else 0) | (FLAG_REMOTE if rtr else 0)
                          | (FLAG_FD if fd else 0))
        self.data += body
        self.data += _PAD[: self.width - n]
        return out

    def take(self) -> FrameBatch:
        """The frames gathered so far, as one batch (and start afresh)."""
        n = len(self.t)
        arr = np.frombuffer(bytes(self.data), np.uint8).reshape(n, self.width)
        batch = FrameBatch(np.array(self.t, dtype=np.int64) / 1e9, np.array(self.ids, np.uint32),
                           np.array(self.ext, bool), np.array(self.dlc, np.uint8), arr,
                           np.array(self.flags, np.uint8))
        self._reset()
        return batch


_PAD = bytes(64)


def iter_recording_frames(path: str | Path, errors: list[str], counts: dict[str, int],
                          batch_size: int = 65536,
                          stream: IO[bytes] | None = None) -> Iterator[FrameBatch]:
    """Frame batches of ``/can/frames`` in one MCAP file, recovering a truncated file.

    Problems are appended to ``errors`` (text) and ``counts`` (by reason);
    ``stream``: read it instead of opening ``path`` (a decompressing stream).
    """
    p = Path(path)
    col = _FrameCollector(counts)
    seen = False
    for topic, log_ns, payload in _iter_records(p, errors, counts, stream):
        if topic != TOPIC_FRAMES:
            continue
        seen = True
        done = col.add(log_ns, payload)
        if done is not None:
            yield done
        if len(col) >= batch_size:
            yield col.take()
    if len(col):
        yield col.take()
    if not seen:
        errors.append(f"{p.name}: no {TOPIC_FRAMES} messages (not a motoprofile recording?)")


def read_recording(paths: str | Path | list[Path], topics: tuple[str, ...] = (
        TOPIC_CLASSES, TOPIC_CURVES, TOPIC_GPS)) -> Recording:
    """Everything readable from one file or a list of files (in the given order).

    Frames of ``/can/frames`` go into one :class:`FrameBatch`; the JSON topics
    listed in ``topics`` into ``json_messages``. A damaged or truncated file
    is read up to its last readable message and the loss is in ``errors``.
    """
    from onboard.can.frames import concat_batches

    files = [Path(paths)] if isinstance(paths, str | Path) else list(paths)
    errors: list[str] = []
    counts: dict[str, int] = {}
    frames = []
    js: dict[str, list[dict[str, Any]]] = {t: [] for t in topics}
    last: int | None = None
    for f in files:
        col = _FrameCollector(counts)
        for topic, log_ns, payload in _iter_records(f, errors, counts):
            last = log_ns if last is None else max(last, log_ns)
            if topic == TOPIC_FRAMES:
                done = col.add(log_ns, payload)
                if done is not None:
                    frames.append(done)
            elif topic in js:
                try:
                    js[topic].append(json.loads(payload))
                except ValueError:
                    counts["read/bad_json_record"] = counts.get("read/bad_json_record", 0) + 1
        if len(col):
            frames.append(col.take())
    return Recording(concat_batches(frames) if frames else empty_batch(), js, errors, counts,
                     None if last is None else last / 1e9)


class RecordingReader(FrameReader):
    """motoprofile's own MCAP recordings (frames of ``/can/frames``)."""

    format_name = "motoprofile MCAP"
    has_channels = False

    def _batches(self) -> Iterator[FrameBatch]:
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


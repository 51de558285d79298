"""Compressed input files, read as streams: ``ride.blf.gz``, ``ride.asc.zst``, ``ride.csv.xz``.

A log compressed with gzip (``.gz``), bzip2 (``.bz2``), xz/LZMA (``.xz``) or
Zstandard (``.zst``) is read through a decompressing stream: nothing is
unpacked to disk, and text formats are parsed line by line as the stream
inflates. The format is the suffix before the compression suffix
(:func:`split_suffix`). Zstandard needs the ``zstandard`` package (the
``motoprofile[zstd]`` extra; asammdf brings it too); the others are in the
standard library.

A damaged stream (a corrupt block, a file cut off before the end-of-stream
marker) never raises out of a read: :class:`DamageTolerantStream` ends the
stream at the damage and keeps the exception in
:attr:`DamageTolerantStream.damage`, so a reader keeps every record before
it and reports the loss like any other damage.

Imports only the standard library (and ``zstandard`` when a ``.zst`` is
opened) and :mod:`onboard.errors`.
"""

from __future__ import annotations

import bz2
import gzip
import io
import lzma
from pathlib import Path
from typing import IO, Any

from onboard.errors import ConfigError

__all__ = [
    "COMPRESSIONS",
    "DamageTolerantStream",
    "open_binary",
    "open_text",
    "split_suffix",
]

#: Compression suffix -> its name in messages.
COMPRESSIONS: dict[str, str] = {".gz": "gzip", ".bz2": "bzip2", ".xz": "xz", ".zst": "zstd"}
_BUFFER_BYTES = 1 << 20


def split_suffix(path: str | Path) -> tuple[str, str | None]:
    """``(format suffix, compression suffix or None)``, both lower case.

    ``ride.blf.gz`` -> ``(".blf", ".gz")``; ``ride.blf`` -> ``(".blf", None)``;
    ``ride.gz`` -> ``("", ".gz")`` (no format named).
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix in COMPRESSIONS:
        return Path(p.stem).suffix.lower(), suffix
    return suffix, None


class DamageTolerantStream(io.RawIOBase):
    """A raw binary stream over a decompressing file object that ends at damage.

    ``inner``: the decompressing file object (``gzip.open(...)`` etc.).
    After the stream ended, :attr:`damage` is the exception that ended it
    early (None: it ended cleanly) and :attr:`bytes_read` how many
    decompressed bytes came before.
    """

    def __init__(self, inner: Any, name: str = "") -> None:
        super().__init__()
        self._inner = inner
        self.name = name
        self.damage: BaseException | None = None
        self.bytes_read = 0
        self._read = getattr(inner, "read1", inner.read)

    def readable(self) -> bool:
        return True

    def readinto(self, buffer: Any) -> int:
        if self.damage is not None:
            return 0
        try:
            # read1: what one step inflates; read(n) of gzip, bz2 and lzma drops the
            # bytes it has inflated when the stream breaks before n are in.
            data = self._read(len(buffer))
        except Exception as exc:  # each decoder has its own types (BadGzipFile, ZstdError, ...)
            self.damage = exc
            return 0
        n = len(data)
        buffer[:n] = data
        self.bytes_read += n
        return n

    def close(self) -> None:
        try:
            self._inner.close()
        finally:
            super().close()


class _ZstdReader:
    """Zstandard frames of ``fh`` decompressed one after the other; a stream that ends
    inside a frame raises ``EOFError`` (zstandard's own stream reader ends silently)."""

    def __init__(self, fh: IO[bytes], zstandard: Any) -> None:
        self._fh = fh
        self._zstd = zstandard
        self._obj = zstandard.ZstdDecompressor().decompressobj()
        self._buf = b""
        self._started = False

    def read(self, n: int) -> bytes:
        while len(self._buf) < n:
            block = self._fh.read(1 << 16)
            if not block:
                if self._started and not self._obj.eof and not self._buf:
                    raise EOFError("the zstd stream ends inside a frame")
                break
            while block:
                if self._obj.eof:
                    self._obj = self._zstd.ZstdDecompressor().decompressobj()
                self._started = True
                self._buf += self._obj.decompress(block)
                block = self._obj.unused_data if self._obj.eof else b""
        out, self._buf = self._buf[:n], self._buf[n:]
        return out

    def close(self) -> None:
        self._fh.close()


def _decompressor(path: Path, compression: str) -> Any:
    if compression == ".gz":
        return gzip.open(path, "rb")
    if compression == ".bz2":
        return bz2.open(path, "rb")
    if compression == ".xz":
        return lzma.open(path, "rb")
    if compression == ".zst":
        try:
            import zstandard
        except ImportError:
            raise ConfigError(f"{path}: reading .zst needs the zstandard package; install it "
                              "with pip install 'motoprofile[zstd]'") from None
        return _ZstdReader(open(path, "rb"), zstandard)
    raise ConfigError(f"{path}: unknown compression {compression!r}; readable are "
                      f"{', '.join(sorted(COMPRESSIONS))}")


def open_binary(path: str | Path) -> tuple[IO[bytes], DamageTolerantStream | None]:
    """A buffered binary stream of ``path``, decompressed if its suffix says so.

    Returns the stream and, for a compressed file, the
    :class:`DamageTolerantStream` under it (to ask for :attr:`damage` once the
    stream is read), else None.
    """
    p = Path(path)
    _fmt, compression = split_suffix(p)
    if compression is None:
        return open(p, "rb"), None
    raw = DamageTolerantStream(_decompressor(p, compression), str(p))
    return io.BufferedReader(raw, _BUFFER_BYTES), raw


def open_text(path: str | Path) -> tuple[IO[str], DamageTolerantStream | None]:
    """A text stream (UTF-8, undecodable bytes replaced, universal newlines) of ``path``,
    decompressed if its suffix says so; the second item as in :func:`open_binary`."""
    stream, raw = open_binary(path)
    return io.TextIOWrapper(stream, encoding="utf-8", errors="replace"), raw

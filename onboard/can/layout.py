"""Bit layouts of DBC signals and the numpy kernels that read and write them.

:class:`SignalLayout` and :class:`MessageLayout` are plain copies of the DBC
metadata cantools parsed (start bit, length, byte order, signedness, IEEE
float, scale, offset, range, multiplexing); :func:`message_layout` makes
them from a ``cantools`` message. The kernels are pure functions over uint8
arrays of shape ``(n_frames, width)``:

- :func:`extract_raw` returns the raw (unscaled) value of one signal in every
  row: uint64 for unsigned, int64 for signed (two's complement, sign-extended
  from ``length`` bits), float64 for IEEE float signals.
- :func:`to_physical` applies ``raw * scale + offset`` with the same
  arithmetic cantools uses (integer product first when scale and offset are
  integers, else float64), so values are bitwise equal to cantools'.
- :func:`insert_raw` is the inverse, for encoding (the simulator).

Bit numbering follows the DBC (and cantools): a little-endian (Intel) signal
starts at its least significant bit, counted ``byte * 8 + bit`` with bit 0
the LSB of a byte; a big-endian (Motorola) signal starts at its most
significant bit in the same "sawtooth" numbering and runs towards the
network order's later bits (MSB of byte 0 is network bit 0).

Imports numpy only (cantools objects are read by attribute, not imported).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "MessageLayout",
    "SignalLayout",
    "UnsupportedLayout",
    "extract_raw",
    "insert_raw",
    "message_layout",
    "to_physical",
]

_U64 = np.uint64


class UnsupportedLayout(Exception):
    """A message the numpy path cannot decode (it falls back to cantools)."""


@dataclass(frozen=True)
class SignalLayout:
    """Where a signal sits in a frame and how its raw value becomes physical.

    ``start_bit`` and ``length`` in bits (DBC numbering, see module doc);
    ``scale``/``offset`` as in the DBC (physical = raw * scale + offset, in
    the DBC's unit); ``minimum``/``maximum`` the DBC range or None;
    ``multiplexer`` names the multiplexer signal this one depends on and
    ``mux_values`` the multiplexer values for which it is present;
    ``choice_values`` are the values a multiplexer's value table names
    (cantools accepts a named value that selects no signal, e.g. a
    "no signals" page).
    """

    name: str
    start_bit: int
    length: int
    little_endian: bool
    signed: bool
    is_float: bool
    scale: float | int
    offset: float | int
    minimum: float | None = None
    maximum: float | None = None
    is_multiplexer: bool = False
    multiplexer: str | None = None
    mux_values: tuple[int, ...] = ()
    choice_values: tuple[int, ...] = ()

    @property
    def integer_conversion(self) -> bool:
        """Whether cantools computes the physical value in integers."""
        return (not self.is_float and isinstance(self.scale, int)
                and isinstance(self.offset, int))

    def bit_span(self) -> tuple[int, int]:
        """The first and last byte index the signal touches."""
        if self.little_endian:
            return self.start_bit // 8, (self.start_bit + self.length - 1) // 8
        msb = _network_bit(self.start_bit)
        return msb // 8, (msb + self.length - 1) // 8


@dataclass(frozen=True)
class MessageLayout:
    """A DBC message: identifier, length in bytes and its signals."""

    name: str
    frame_id: int
    is_extended: bool
    length: int
    signals: tuple[SignalLayout, ...]

    def signal(self, name: str) -> SignalLayout:
        """The signal called ``name``."""
        for s in self.signals:
            if s.name == name:
                return s
        raise KeyError(name)

    @property
    def multiplexers(self) -> tuple[SignalLayout, ...]:
        """The multiplexer signals (outermost first as in the DBC)."""
        return tuple(s for s in self.signals if s.is_multiplexer)

    def mux_values_of(self, multiplexer: str) -> tuple[int, ...]:
        """Every value of ``multiplexer`` that cantools decodes: those selecting at
        least one signal and those its value table names (as cantools' codec)."""
        vals = {v for s in self.signals if s.multiplexer == multiplexer for v in s.mux_values}
        vals.update(self.signal(multiplexer).choice_values)
        return tuple(sorted(vals))


def _number(x: Any) -> float | int:
    # cantools keeps ints as ints; bool/other numerics become float.
    return x if isinstance(x, int) and not isinstance(x, bool) else float(x)


def _choice_values(signal: Any) -> tuple[int, ...]:
    """The named values of a multiplexer signal (cantools decodes them even when they
    select no signal); empty for other signals."""
    choices = getattr(signal.conversion, "choices", None) if signal.is_multiplexer else None
    return tuple(sorted(int(k) for k in (choices or {})))


def message_layout(message: Any) -> MessageLayout:
    """The layout of a ``cantools.database.can.Message``.

    Raises :class:`UnsupportedLayout` for container messages and signals the
    kernels do not handle (float signals other than 32/64 bits, lengths over
    64 bits); such messages are decoded with cantools instead.
    """
    if getattr(message, "is_container", False):
        raise UnsupportedLayout(f"{message.name} is a container message")
    sigs = []
    for s in message.signals:
        if s.length < 1 or s.length > 64 or (s.is_float and s.length not in (32, 64)):
            raise UnsupportedLayout(f"{message.name}.{s.name}: {s.length}-bit signal")
        conv = s.conversion
        sigs.append(SignalLayout(
            name=s.name, start_bit=int(s.start), length=int(s.length),
            little_endian=s.byte_order == "little_endian", signed=bool(s.is_signed),
            is_float=bool(s.is_float), scale=_number(conv.scale if hasattr(conv, "scale")
                                                      else 1),
            offset=_number(conv.offset if hasattr(conv, "offset") else 0),
            minimum=None if s.minimum is None else float(s.minimum),
            maximum=None if s.maximum is None else float(s.maximum),
            is_multiplexer=bool(s.is_multiplexer), multiplexer=s.multiplexer_signal,
            mux_values=tuple(int(v) for v in (s.multiplexer_ids or ())),
            choice_values=_choice_values(s)))
    return MessageLayout(name=message.name, frame_id=int(message.frame_id),
                         is_extended=bool(message.is_extended_frame),
                         length=int(message.length), signals=tuple(sigs))


def _network_bit(sawtooth_bit: int) -> int:
    """Network bit index (0 = MSB of byte 0) of a DBC sawtooth bit number."""
    return 8 * (sawtooth_bit // 8) + 7 - sawtooth_bit % 8


def _mask(length: int) -> np.uint64:
    return _U64((1 << length) - 1)


def _le_window(data: np.ndarray, first: int, nbytes: int) -> np.ndarray:
    """uint64 of ``nbytes`` (<= 8) bytes from ``first`` on, byte ``first`` least significant."""
    if nbytes == 8 and data.shape[1] >= first + 8:
        return np.ascontiguousarray(data[:, first:first + 8]).view("<u8")[:, 0]
    word = np.zeros(data.shape[0], _U64)
    for k in range(nbytes):
        word |= data[:, first + k].astype(_U64) << _U64(8 * k)
    return word


def _be_window(data: np.ndarray, first: int, nbytes: int) -> np.ndarray:
    """uint64 of ``nbytes`` (<= 8) bytes from ``first`` on, byte ``first`` most significant."""
    if nbytes == 8 and data.shape[1] >= first + 8:
        return np.ascontiguousarray(data[:, first:first + 8]).view(">u8")[:, 0].astype(_U64)
    word = np.zeros(data.shape[0], _U64)
    for k in range(nbytes):
        word = (word << _U64(8)) | data[:, first + k].astype(_U64)
    return word


def _unsigned_bits(data: np.ndarray, sig: SignalLayout) -> np.ndarray:
    """The signal's bits as uint64 (no sign, no scaling)."""
    n_len = sig.length
    if sig.little_endian:
        first = sig.start_bit // 8
        shift = sig.start_bit % 8
        last = (sig.start_bit + n_len - 1) // 8
        nbytes = last - first + 1
        if nbytes <= 8:
            word = _le_window(data, first, nbytes) >> _U64(shift)
        else:  # 64-bit field not byte aligned: 9 bytes
            low = _le_window(data, first, 8) >> _U64(shift)
            word = low | (data[:, last].astype(_U64) << _U64(64 - shift))
    else:
        msb = _network_bit(sig.start_bit)
        lsb = msb + n_len - 1
        first, last = msb // 8, lsb // 8
        nbytes = last - first + 1
        tail = 8 * (last + 1) - 1 - lsb  # bits after the LSB in the last byte
        if nbytes <= 8:
            word = _be_window(data, first, nbytes) >> _U64(tail)
        else:
            high = _be_window(data, first, 8) << _U64(8 - tail)
            word = high | (data[:, last].astype(_U64) >> _U64(tail))
    return word & _mask(n_len) if n_len < 64 else word


def extract_raw(data: np.ndarray, sig: SignalLayout) -> np.ndarray:
    """Raw value of ``sig`` in every row of ``data`` (uint8, ``(n, width)``).

    uint64 for unsigned signals, int64 (sign-extended) for signed ones,
    float64 for IEEE float signals. ``width`` must cover the signal's bytes.
    """
    bits = _unsigned_bits(data, sig)
    if sig.is_float:
        # Any bit pattern is a float (NaN and inf included), as in cantools.
        with np.errstate(invalid="ignore", over="ignore"):
            if sig.length == 32:
                return bits.astype(np.uint32).view(np.float32).astype(np.float64)
            return bits.view(np.float64).copy()
    if not sig.signed:
        return bits
    if sig.length == 64:
        return bits.view(np.int64).copy()
    half = _U64(1 << (sig.length - 1))
    return (bits ^ half).astype(np.int64) - np.int64(1 << (sig.length - 1))


def to_physical(raw: np.ndarray, sig: SignalLayout) -> np.ndarray:
    """``raw * scale + offset`` as float64, bitwise like cantools' Python arithmetic.

    cantools multiplies Python ints exactly when scale and offset are
    integers (and converts once at the end); with a float scale Python
    converts the int raw value to float first, exactly as numpy does.
    """
    if sig.is_float or not isinstance(sig.scale, int):
        with np.errstate(invalid="ignore", over="ignore"):  # inf * 0 etc., as Python gives
            return raw.astype(np.float64) * float(sig.scale) + sig.offset
    scale, offset = int(sig.scale), sig.offset
    lo, hi = _raw_range(sig)
    extremes = [lo * scale, hi * scale]
    if isinstance(offset, int):
        extremes = [e + offset for e in extremes]
    if all(-(2**63) <= e < 2**63 for e in extremes):
        product = raw.astype(np.int64) * np.int64(scale)
        if isinstance(offset, int):
            return (product + np.int64(offset)).astype(np.float64)
        return product.astype(np.float64) + offset
    # Beyond int64: Python ints, as cantools does (rare: 64-bit raw with a scale).
    obj = [int(r) * scale + offset for r in raw.tolist()]
    return np.array([float(v) for v in obj], dtype=np.float64)


def _raw_range(sig: SignalLayout) -> tuple[int, int]:
    if sig.signed:
        return -(1 << (sig.length - 1)), (1 << (sig.length - 1)) - 1
    return 0, (1 << sig.length) - 1


def insert_raw(data: np.ndarray, sig: SignalLayout, raw: np.ndarray) -> None:
    """Write raw values of ``sig`` into ``data`` (uint8, ``(n, width)``) in place.

    ``raw``: integers (two's complement is taken modulo ``2**length``) or, for
    float signals, floats. Bits outside the signal are kept.
    """
    if sig.is_float:
        f = np.asarray(raw, dtype=np.float32 if sig.length == 32 else np.float64)
        bits = f.view(np.uint32 if sig.length == 32 else np.uint64).astype(_U64)
    else:
        bits = np.asarray(raw).astype(np.int64).view(_U64)
    if sig.length < 64:
        bits = bits & _mask(sig.length)
    if sig.little_endian:
        positions = [sig.start_bit + k for k in range(sig.length)]  # LSB first
        seq = [(p // 8, p % 8) for p in positions]
    else:
        msb = _network_bit(sig.start_bit)
        net = [msb + sig.length - 1 - k for k in range(sig.length)]  # LSB first
        seq = [(q // 8, 7 - q % 8) for q in net]
    # Group the value's bits per byte so each byte is written once.
    per_byte: dict[int, list[tuple[int, int]]] = {}
    for k, (byte, bit) in enumerate(seq):
        per_byte.setdefault(byte, []).append((k, bit))
    for byte, pairs in per_byte.items():
        clear = np.uint8(0xFF ^ sum(1 << bit for _, bit in pairs))
        value = np.zeros(bits.shape, np.uint8)
        for k, bit in pairs:
            value |= (((bits >> _U64(k)) & _U64(1)).astype(np.uint8) << np.uint8(bit))
        data[:, byte] = (data[:, byte] & clear) | value

"""The numpy decoder equals cantools, on the demo DBC and on random DBCs."""

from __future__ import annotations

import cantools
import numpy as np
import pytest
from cantools.database.can import Database, Message, Signal
from cantools.database.conversion import BaseConversion
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from onboard.can.dbc import DEMO_DBC, load_dbc
from onboard.can.decode import CantoolsDecoder, NumpyDecoder
from onboard.can.frames import FLAG_ERROR, FLAG_REMOTE, FrameBatch, frames_from_messages
from onboard.can.layout import extract_raw, insert_raw, message_layout


def _random_frames(db, n: int, seed: int, width: int = 8, short_every: int = 37) -> FrameBatch:
    """Random payloads of every DBC message, some unknown ids, short frames and flags."""
    rng = np.random.default_rng(seed)
    ids = [(m.frame_id, m.is_extended_frame) for m in db.messages] + [(0x7FF, False),
                                                                       (0x1FFFFFFF, True)]
    pick = rng.integers(0, len(ids), n)
    dlc = np.array([min(width, db.messages[i].length) if i < len(db.messages) else 8
                    for i in pick], np.uint8)
    dlc[::short_every] = dlc[::short_every] // 2  # wrong DLC
    flags = np.zeros(n, np.uint8)
    flags[5::101] = FLAG_ERROR
    flags[7::103] = FLAG_REMOTE
    data = rng.integers(0, 256, (n, width), dtype=np.uint8)
    data[np.arange(width)[None, :] >= dlc[:, None]] = 0
    return FrameBatch(np.arange(n) * 1e-3 + 1.7e9,
                      np.array([ids[i][0] for i in pick], np.uint32),
                      np.array([ids[i][1] for i in pick]), dlc, data, flags)


def _assert_same(db, batch: FrameBatch) -> None:
    fast = NumpyDecoder(db).decode(batch)
    ref = CantoolsDecoder(db).decode(batch)
    assert fast.counts == ref.counts
    assert set(fast.signals) == set(ref.signals)
    for key, want in ref.signals.items():
        got = fast.signals[key]
        np.testing.assert_array_equal(got.t_s, want.t_s, err_msg=str(key))
        # Bitwise equal (NaN cannot occur: cantools never yields NaN for integers).
        np.testing.assert_array_equal(got.value, want.value, err_msg=str(key))


def test_demo_dbc_every_signal_equals_cantools() -> None:
    db = load_dbc(DEMO_DBC)
    batch = _random_frames(db, 20_000, seed=1)
    _assert_same(db, batch)
    fast = NumpyDecoder(db).decode(batch)
    # Every reason occurs, so every counting path was compared.
    assert {"can/unknown_id", "can/wrong_dlc", "can/unknown_mux", "can/error_frame",
            "can/remote_frame"} <= set(fast.counts)
    assert not NumpyDecoder(db).fallback_messages
    assert all(s.value.size for s in fast.signals.values())


def test_known_values_big_endian_signed_and_mux() -> None:
    # Hand-made payloads; expected values worked out from the DBC by hand.
    db = load_dbc(DEMO_DBC)
    imu = bytes([0xFC, 0x18, 0, 0, 0, 0, 0, 0])  # RollAngle 0xFC18 = -1000 -> -10.00 deg
    gnss = bytes([0x05, 0x40, 0x42, 0x0F, 0, 0, 0, 0])  # page 1, fix, lon 1_000_000 -> 0.1 deg
    msgs = [cantools_message(db, "Imu", imu), cantools_message(db, "Gnss", gnss)]
    out = NumpyDecoder(db, {"Imu": ["RollAngle"], "Gnss": ["Longitude", "Latitude"]}).decode(
        frames_from_messages(msgs))
    assert out.signals[("Imu", "RollAngle")].value.tolist() == [-10.0]
    assert out.signals[("Gnss", "Longitude")].value.tolist() == [pytest.approx(0.1, abs=1e-12)]
    assert out.signals[("Gnss", "Latitude")].value.size == 0


# The shape of cantools' own tests/files/dbc/multiplex_choices.dbc, Message2: the
# multiplexer's value table names 4 ("MULTIPLEXOR_4_NO_SIGNALS"), which selects no
# signal; cantools decodes such a frame (only the multiplexer), so must the numpy path.
_MUX_CHOICES_DBC = """VERSION ""
NS_ :
BS_:
BU_:
BO_ 2148676695 Message2: 8 Vector__XXX
 SG_ BIT_L m8 : 24|1@1+ (1,0) [0|0] "" Vector__XXX
 SG_ BIT_G m8 : 23|1@1+ (1,0) [0|0] "" Vector__XXX
 SG_ BIT_K m24 : 28|1@1+ (1,0) [0|0] "" Vector__XXX
 SG_ Multiplexor M : 2|6@1+ (1,0) [0|0] "" Vector__XXX

VAL_ 2148676695 Multiplexor 4 "MULTIPLEXOR_4_NO_SIGNALS" 8 "MULTIPLEXOR_8" 24 "MULTIPLEXOR_24" ;
"""


def test_a_named_multiplexer_value_without_signals_yields_the_multiplexer() -> None:
    db = cantools.database.load_string(_MUX_CHOICES_DBC, "dbc")
    msg = db.get_message_by_name("Message2")
    # Multiplexor sits at bits 2..7: value v is the byte v << 2.
    payloads = [bytes([v << 2, 0, 0, 0xFF, 0xFF, 0, 0, 0]) for v in (4, 8, 24, 5)]
    batch = frames_from_messages([cantools_message(db, "Message2", p) for p in payloads])
    assert msg.decode(payloads[0], decode_choices=False) == {"Multiplexor": 4}  # cantools
    fast = NumpyDecoder(db).decode(batch)
    assert fast.signals[("Message2", "Multiplexor")].value.tolist() == [4, 8, 24]
    assert fast.counts == {"can/unknown_mux": 1}  # 5 is named nowhere
    _assert_same(db, batch)


def cantools_message(db, name: str, data: bytes):
    import can

    m = db.get_message_by_name(name)
    return can.Message(timestamp=1.0, arbitration_id=m.frame_id,
                       is_extended_id=m.is_extended_frame, data=data)


def test_insert_raw_round_trips_and_matches_cantools_encode() -> None:
    db = load_dbc(DEMO_DBC)
    rng = np.random.default_rng(3)
    for msg in db.messages:
        lay = message_layout(msg)
        if lay.multiplexers:
            continue
        n = 50
        data = np.zeros((n, 8), np.uint8)
        raws = {}
        for s in lay.signals:
            lo, hi = (-(1 << (s.length - 1)), (1 << (s.length - 1))) if s.signed else (
                0, 1 << s.length)
            raws[s.name] = rng.integers(lo, hi, n)
            insert_raw(data, s, raws[s.name])
        for s in lay.signals:
            np.testing.assert_array_equal(extract_raw(data, s), raws[s.name])
        for i in range(n):
            want = msg.encode({s.name: int(raws[s.name][i]) for s in lay.signals},
                              scaling=False, strict=False)
            assert data[i, :msg.length].tobytes() == want


# -- random DBCs ------------------------------------------------------------------------

def _bits_le(start: int, length: int) -> set[int]:
    return {start + k for k in range(length)}


def _bits_be(start: int, length: int) -> set[int]:
    msb = 8 * (start // 8) + 7 - start % 8
    net = [msb + k for k in range(length)]
    return {8 * (q // 8) + 7 - q % 8 for q in net}


@st.composite
def random_message(draw, frame_id: int):
    length = draw(st.sampled_from([1, 2, 3, 4, 5, 6, 7, 8, 8, 8, 12, 16, 24, 32, 48, 64]))
    n_bits = 8 * length
    used: set[int] = set()
    signals = []
    mux_name = None
    if draw(st.booleans()) and n_bits >= 8:
        mux_len = draw(st.integers(1, 4))
        mux_start = draw(st.integers(0, n_bits - mux_len))
        used |= _bits_le(mux_start, mux_len)
        mux_name = "Mux"
        signals.append(Signal("Mux", start=mux_start, length=mux_len, is_multiplexer=True))
        mux_values = draw(st.lists(st.integers(0, (1 << mux_len) - 1), min_size=1,
                                   max_size=3, unique=True))
    for k in range(draw(st.integers(1, 6))):
        bits = draw(st.integers(1, 64))
        little = draw(st.booleans())
        is_float = draw(st.integers(0, 9)) == 0 and bits >= 32
        if is_float:
            bits = draw(st.sampled_from([32, 64]))
        if bits > n_bits:
            continue
        # A few random start bits; keep the first whose bits are free and inside.
        start = None
        for cand in draw(st.lists(st.integers(0, n_bits - 1), min_size=4, max_size=4)):
            occ = _bits_le(cand, bits) if little else _bits_be(cand, bits)
            if max(occ) < n_bits and not occ & used:
                start = cand
                break
        if start is None:
            continue
        used |= _bits_le(start, bits) if little else _bits_be(start, bits)
        signed = draw(st.booleans()) and not is_float
        kind = draw(st.sampled_from(["identity", "int", "float", "float"]))
        if kind == "identity":
            scale, offset = 1, 0
        elif kind == "int":
            scale, offset = draw(st.integers(-5, 50).filter(bool)), draw(st.integers(-1000, 1000))
        else:
            scale = draw(st.floats(1e-6, 1e3, allow_nan=False) | st.sampled_from(
                [0.1, 0.01, 1e-7, 0.25, -0.5, 1 / 3.6]))
            offset = draw(st.floats(-1e4, 1e4, allow_nan=False) | st.just(0.0))
        conversion = BaseConversion.factory(scale=scale, offset=offset, choices=None,
                                            is_float=is_float)
        mux_ids = None
        if mux_name is not None and draw(st.booleans()):
            mux_ids = draw(st.lists(st.sampled_from(mux_values), min_size=1, max_size=2,
                                    unique=True))
        signals.append(Signal(
            f"S{k}", start=start, length=bits, byte_order="little_endian" if little
            else "big_endian", is_signed=signed, conversion=conversion,
            multiplexer_ids=mux_ids, multiplexer_signal=mux_name if mux_ids else None))
    if not any(s.name != "Mux" for s in signals):
        signals.append(Signal("Pad", start=n_bits - 1, length=1)
                       if (n_bits - 1) not in used else Signal("Mux2", start=0, length=0))
    extended = draw(st.booleans())
    return Message(frame_id=frame_id | (0x1000 if extended else 0), name=f"M{frame_id}",
                   length=length, signals=[s for s in signals if s.length > 0],
                   is_extended_frame=extended, strict=False)


@st.composite
def random_database(draw):
    messages = [draw(random_message(0x100 + 0x10 * i)) for i in range(draw(st.integers(1, 4)))]
    db = Database(messages=messages, strict=False)
    # Round-trip through DBC text so the decoders see what a DBC file gives.
    return cantools.database.load_string(db.as_dbc_string(), database_format="dbc",
                                         strict=False)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(db=random_database(), seed=st.integers(0, 2**31))
def test_random_dbcs_equal_cantools(db, seed: int) -> None:
    width = 64 if any(m.length > 8 for m in db.messages) else 8
    _assert_same(db, _random_frames(db, 400, seed, width=width, short_every=29))

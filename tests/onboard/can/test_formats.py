"""Every CAN log format behind open_reader, the same frames back, damage reported."""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path

import can
import numpy as np
import pytest

from onboard.can.formats import READERS, is_can_log, open_reader
from onboard.can.frames import FLAG_ERROR, FrameBatch, concat_batches, messages_from_frames
from onboard.can.mcap_format import McapRecorder
from onboard.can.session import RideSession
from onboard.errors import InputError
from onboard.pipeline import classify_signals

# Time stamp resolution of each format as python-can writes it, s (ASC: its "date"
# header carries milliseconds, the frame offsets microseconds).
RESOLUTION_S = {".asc": 1e-3, ".blf": 1e-8, ".log": 1e-6, ".trc": 1e-6, ".csv": 1e-6,
                ".mcap": 5e-7}  # MCAP: ns, read back into float64 Unix time (ulp 2.4e-7 s)


def write(path: Path, batch: FrameBatch) -> Path:
    if path.suffix == ".mcap":
        rec = McapRecorder(path=path)
        rec.on_frames(batch)
        rec.stop()
        return path
    writer = can.Logger(str(path))
    for m in messages_from_frames(batch, channel=0):
        writer.on_message_received(m)
    writer.stop()
    return path


def read_all(path: Path) -> tuple[FrameBatch, object]:
    reader = open_reader(path, batch_size=5000)
    return concat_batches(list(reader.batches())), reader


@pytest.mark.parametrize("suffix", sorted(RESOLUTION_S))
def test_same_frames_back(tmp_path: Path, short_frames: FrameBatch, suffix: str) -> None:
    path = write(tmp_path / f"ride{suffix}", short_frames)
    assert is_can_log(path)
    got, reader = read_all(path)
    assert reader.errors == [] or (suffix == ".blf" and "objects" in reader.errors[0])
    assert reader.counts == {}
    assert len(got) == len(short_frames)
    np.testing.assert_array_equal(got.arbitration_id, short_frames.arbitration_id)
    np.testing.assert_array_equal(got.is_extended, short_frames.is_extended)
    np.testing.assert_array_equal(got.dlc, short_frames.dlc)
    np.testing.assert_array_equal(got.data, short_frames.data)
    # Absolute time stamps (ASC included), to the format's resolution.
    np.testing.assert_allclose(got.t_s, short_frames.t_s, rtol=0, atol=RESOLUTION_S[suffix])
    np.testing.assert_allclose(got.t_s - got.t_s[0], short_frames.t_s - short_frames.t_s[0],
                               rtol=0, atol=2e-6)


def test_suffix_table_covers_python_can_formats() -> None:
    assert {".asc", ".blf", ".log", ".trc", ".csv", ".mf4", ".mcap"} <= set(READERS)


def test_can_csv_told_apart_from_decoded_csv(tmp_path: Path, short_frames: FrameBatch) -> None:
    can_csv = write(tmp_path / "frames.csv", short_frames.select(np.arange(10)))
    decoded = tmp_path / "decoded.csv"
    decoded.write_text("t_s,speed_mps,susp_front_m,susp_rear_m,lean_rad\n0,1,0,0,0\n")
    assert is_can_log(can_csv) and not is_can_log(decoded)
    with pytest.raises(InputError, match="not a python-can CSV"):
        open_reader(decoded)
    with pytest.raises(InputError, match="unknown CAN log format"):
        open_reader(tmp_path / "x.xyz")


def _classes(log) -> list:
    return [r.road_class for r in log.seconds]


@pytest.mark.parametrize("suffix", [".blf", ".asc", ".log", ".trc", ".csv", ".mcap"])
def test_classes_equal_the_decoded_csv_route(tmp_path: Path, short_frames, short_ride,
                                             demo_db, demo_map, vehicle, suffix: str) -> None:
    path = write(tmp_path / f"ride{suffix}", short_frames)
    session = RideSession(demo_db, demo_map, vehicle, source_digest="x")
    reader = open_reader(path)
    for b in reader.batches():
        session.push(b)
    log = session.finish(source_counts=reader.counts)
    ref = classify_signals(short_ride.signals(), vehicle, vehicle_id="v",
                           start_time=datetime(2026, 5, 1, tzinfo=UTC), source_digest="y")
    a, b = _classes(log), _classes(ref)
    assert len(a) == len(b) and sum(x is not None for x in b) >= 20
    same = sum(x == y for x, y in zip(a, b, strict=True)) / len(b)
    assert same >= 0.99  # issue 4: same class on at least 99 % of seconds
    start = datetime.fromtimestamp(1777624200.0001, tz=UTC)
    assert abs((log.start_time - start).total_seconds()) <= RESOLUTION_S.get(suffix, 1e-6)
    assert len(log.curves) == len(ref.curves) >= 1
    assert log.rejected_frames == {}


# -- damaged files -------------------------------------------------------------------------

@pytest.mark.parametrize("suffix", [".blf", ".asc", ".mcap", ".log", ".trc"])
@pytest.mark.parametrize("cut", [0.5, 0.93])
def test_truncated_files_keep_what_they_can(tmp_path: Path, short_frames, suffix: str,
                                            cut: float) -> None:
    full = write(tmp_path / f"full{suffix}", short_frames)
    raw = full.read_bytes()
    part = tmp_path / f"part{suffix}"
    k = int(len(raw) * cut)
    if raw[k - 1: k] in (b"\n", b"\r"):  # cut inside a line, as a crash does (mostly):
        while raw[k - 1: k] in (b"\n", b"\r"):
            k -= 1
        k -= 1  # a complete line without its newline is a complete frame (TRC, ASC)
    part.write_bytes(raw[:k])
    got, reader = read_all(part)
    # Something was kept, the leading frames; at half the file not everything (at 93 %
    # an MCAP may lose only its summary and index, which hold no frames).
    assert 0 < len(got) <= len(short_frames)
    assert cut > 0.9 or len(got) < len(short_frames)
    np.testing.assert_array_equal(got.arbitration_id, short_frames.arbitration_id[: len(got)])
    np.testing.assert_array_equal(got.data, short_frames.data[: len(got)])
    assert reader.errors, "a truncated file must be reported"


def test_corrupt_blf_body_is_reported(tmp_path: Path, short_frames) -> None:
    full = write(tmp_path / "full.blf", short_frames)
    raw = bytearray(full.read_bytes())
    mid = len(raw) // 2
    raw[mid: mid + 64] = b"\xAB" * 64
    (tmp_path / "bad.blf").write_bytes(bytes(raw))
    got, reader = read_all(tmp_path / "bad.blf")
    assert 0 < len(got) < len(short_frames)
    assert reader.counts.get("read/damaged_file") == 1 and "stopped after" in reader.errors[0]


def test_corrupt_asc_lines_are_reported_not_fatal(tmp_path: Path, short_frames) -> None:
    full = write(tmp_path / "full.asc", short_frames)
    lines = full.read_text().splitlines(keepends=True)
    for k in (len(lines) // 3, len(lines) // 2):
        lines.insert(k, "   12.5 1 1FFF Rx d 8 zz yy xx\n")
    (tmp_path / "bad.asc").write_text("".join(lines))
    got, reader = read_all(tmp_path / "bad.asc")
    assert len(got) == len(short_frames)  # every good line is still read
    np.testing.assert_array_equal(got.data, short_frames.data)
    assert reader.counts == {"read/bad_line": 2} and "skipped" in reader.errors[0]


def test_garbage_file_is_a_clear_error(tmp_path: Path) -> None:
    for suffix in (".blf", ".mcap"):
        p = tmp_path / f"junk{suffix}"
        p.write_bytes(b"\x00garbage" * 100)
        with pytest.raises(InputError, match="not"):
            list(open_reader(p).batches())


def test_fast_blf_path_equals_python_can(tmp_path: Path, short_frames) -> None:
    from onboard.can.blf import BlfReader, FastBlfReader

    path = write(tmp_path / "r.blf", short_frames)
    fast = concat_batches(list(FastBlfReader(path).batches()))
    slow = concat_batches(list(BlfReader(path).batches()))
    for name in ("t_s", "arbitration_id", "is_extended", "dlc", "data", "flags"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(slow, name), err_msg=name)
    # A file with error frames and CAN FD takes python-can's path, losing nothing.
    mixed = [can.Message(timestamp=1.7e9 + i, arbitration_id=0x100 + i, data=bytes(8))
             for i in range(5)]
    mixed.append(can.Message(timestamp=1.7e9 + 6, is_error_frame=True))
    mixed.append(can.Message(timestamp=1.7e9 + 7, arbitration_id=0x7, is_fd=True,
                             data=bytes(range(12))))
    with can.BLFWriter(str(tmp_path / "m.blf")) as w:
        for m in mixed:
            w.on_message_received(m)
    got = concat_batches(list(FastBlfReader(tmp_path / "m.blf").batches()))
    assert len(got) == 7 and got.flags[5] & FLAG_ERROR and got.data.shape[1] == 64


def test_mf4_with_the_extra(tmp_path: Path, short_frames) -> None:
    pytest.importorskip("asammdf", reason="reading .mf4 needs the mf4 extra (asammdf)")
    sub = short_frames.select(np.arange(3000))
    path = write(tmp_path / "r.mf4", sub)
    got, reader = read_all(path)
    assert reader.errors == [] and len(got) == len(sub)
    np.testing.assert_array_equal(got.data, sub.data)
    np.testing.assert_array_equal(got.arbitration_id, sub.arbitration_id)
    np.testing.assert_allclose(got.t_s, sub.t_s, rtol=0, atol=1e-5)


# Issue 15 item 15: a binary .trc printed 2,537 lines of raw bytes before its error.
_BINARY = np.random.default_rng(15).integers(0, 256, 200_000, dtype=np.uint8).tobytes()


@pytest.mark.parametrize("suffix", [".trc", ".asc", ".log", ".csv", ".blf", ".mcap", ".mf4"])
def test_a_binary_file_gives_one_short_line(tmp_path: Path, suffix: str) -> None:
    # In a subprocess: what python-can logs reaches the terminal only there (pytest
    # captures log records in process).
    import subprocess
    import sys

    if suffix == ".mf4":
        pytest.importorskip("asammdf", reason="the mf4 extra")
    src = tmp_path / f"bin{suffix}"
    # A .csv is read as a CAN log only with python-can's header line.
    src.write_bytes((b"timestamp,arbitration_id,extended,remote,error,dlc,data\n"
                     if suffix == ".csv" else b"") + _BINARY)
    done = subprocess.run([sys.executable, "-m", "motoprofile", "onboard", "classify", str(src),
                           "-o", str(tmp_path / "o.json")], capture_output=True, text=True,
                          errors="replace", timeout=120)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("motoprofile: error:"), done.stderr[:3000]
    assert len(lines[0]) < 1000, lines[0]  # excerpts, not the file
    assert done.stdout == ""


def test_damage_in_the_middle_is_quoted_as_an_excerpt(tmp_path: Path, short_frames) -> None:
    good = write(tmp_path / "ride.trc", short_frames).read_bytes().splitlines(keepends=True)
    mid = len(good) // 2
    bad = tmp_path / "bad.trc"
    bad.write_bytes(b"".join(good[:mid]) + _BINARY.replace(b"\n", b" ") + b"\n"
                    + b"".join(good[mid:]))
    frames, reader = read_all(bad)
    assert len(frames) >= len(short_frames) - 2  # the rest of the file is read
    assert reader.errors and all(len(e) < 400 for e in reader.errors), reader.errors
    assert sum(v for k, v in reader.counts.items() if k.startswith("read/")) >= 1

"""Compressed logs read as streams, one bus of a multi-bus log, a last line without newline."""

from __future__ import annotations

import bz2
import gzip
import lzma
from pathlib import Path

import can
import numpy as np
import pytest

from onboard.can.formats import READERS, is_can_log, open_reader
from onboard.can.frames import FrameBatch, concat_batches, messages_from_frames
from onboard.can.mcap_format import McapRecorder
from onboard.compression import split_suffix
from onboard.errors import ConfigError, InputError

zstandard = pytest.importorskip("zstandard")

COMPRESS = {".gz": gzip.compress, ".bz2": bz2.compress, ".xz": lzma.compress,
            ".zst": lambda b: zstandard.ZstdCompressor().compress(b)}


def write(path: Path, batch: FrameBatch, channel: int | str = 0) -> Path:
    if path.suffix == ".mcap":
        rec = McapRecorder(path=path)
        rec.on_frames(batch)
        rec.stop()
        return path
    writer = can.Logger(str(path))
    for m in messages_from_frames(batch, channel=channel):
        writer.on_message_received(m)
    writer.stop()
    return path


def read_all(path: Path, channel: str | None = None):
    reader = open_reader(path, batch_size=4000, channel=channel)
    return concat_batches(list(reader.batches())), reader


@pytest.fixture(scope="module")
def frames(short_frames) -> FrameBatch:
    return short_frames.select(np.arange(6000))


def test_split_suffix() -> None:
    assert split_suffix("a/ride.BLF.GZ") == (".blf", ".gz")
    assert split_suffix("ride.asc") == (".asc", None)
    assert split_suffix("ride.zst") == ("", ".zst")


@pytest.mark.parametrize("compression", sorted(COMPRESS))
@pytest.mark.parametrize("suffix", sorted(READERS))
def test_compressed_logs_give_the_same_frames(tmp_path: Path, frames, suffix: str,
                                              compression: str) -> None:
    if suffix == ".mf4":
        pytest.importorskip("asammdf")
    plain = write(tmp_path / f"ride{suffix}", frames)
    packed = tmp_path / f"ride{suffix}{compression}"
    packed.write_bytes(COMPRESS[compression](plain.read_bytes()))
    assert is_can_log(packed)
    want, want_reader = read_all(plain)
    got, reader = read_all(packed)
    assert reader.errors == want_reader.errors == [] or suffix == ".blf"
    assert reader.counts == want_reader.counts
    assert len(got) == len(want) == len(frames)
    np.testing.assert_array_equal(got.t_s, want.t_s)
    np.testing.assert_array_equal(got.data, want.data)
    np.testing.assert_array_equal(got.arbitration_id, want.arbitration_id)
    # Nothing was unpacked beside the file.
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([plain.name, packed.name])


@pytest.mark.parametrize("compression", sorted(COMPRESS))
@pytest.mark.parametrize("suffix", [".asc", ".blf", ".log", ".trc", ".mcap"])
def test_a_damaged_stream_is_read_up_to_the_damage(tmp_path: Path, frames, suffix: str,
                                                   compression: str) -> None:
    plain = write(tmp_path / f"ride{suffix}", frames)
    packed = COMPRESS[compression](plain.read_bytes())
    damaged = tmp_path / f"bad{suffix}{compression}"
    damaged.write_bytes(packed[: len(packed) * 6 // 10])  # cut off: no end-of-stream marker
    try:
        got, reader = read_all(damaged)
    except InputError as exc:
        # bzip2 inflates whole 900 kB blocks, zstd 128 kB ones: a small binary log
        # cut inside its first block gives nothing, not even its header, and that
        # is one line saying so.
        assert suffix in (".blf", ".mcap") and compression in (".bz2", ".zst")
        assert "stream is damaged after 0 bytes" in str(exc)
        return
    assert reader.counts.get("read/damaged_stream") == 1, reader.counts
    assert any("stream is damaged" in e for e in reader.errors)
    assert len(got) < len(frames)
    # What came before the damage is exactly the start of the log.
    if len(got):
        np.testing.assert_array_equal(got.data, frames.data[: len(got)])
    if suffix in (".asc", ".log", ".trc") and compression != ".bz2":
        # Text streams are parsed as they inflate (bzip2 inflates whole 900 kB blocks,
        # and this log fits into one).
        assert len(got) > 0


def test_garbage_inside_a_gzip_stream_is_counted(tmp_path: Path, frames) -> None:
    plain = write(tmp_path / "ride.asc", frames)
    packed = bytearray(gzip.compress(plain.read_bytes()))
    middle = len(packed) // 2
    packed[middle: middle + 64] = bytes(64)  # a corrupt block, the header intact
    bad = tmp_path / "bad.asc.gz"
    bad.write_bytes(bytes(packed))
    got, reader = read_all(bad)
    assert reader.counts.get("read/damaged_stream") == 1
    assert 0 < len(got) < len(frames)


def test_unknown_format_inside_the_compression_is_named(tmp_path: Path) -> None:
    p = tmp_path / "ride.xyz.gz"
    p.write_bytes(gzip.compress(b"hello"))
    with pytest.raises(Exception, match=r"unknown CAN log format '\.xyz\.gz'"):
        open_reader(p)


# -- buses -----------------------------------------------------------------------------

def _two_buses(frames: FrameBatch, tmp_path: Path, suffix: str, names: tuple[object, object]
               ) -> tuple[Path, np.ndarray]:
    """Frames alternately on two buses; returns the file and the mask of bus A."""
    on_a = np.arange(len(frames)) % 3 != 0
    msgs = []
    for i, m in enumerate(messages_from_frames(frames)):
        m.channel = names[0] if on_a[i] else names[1]
        msgs.append(m)
    path = tmp_path / f"buses{suffix}"
    writer = can.Logger(str(path))
    for m in msgs:
        writer.on_message_received(m)
    writer.stop()
    return path, on_a


# The labels as each file counts its buses: python-can writes channel 0 as "1" in ASC,
# BLF and TRC (their numbering starts at 1, as CANalyzer shows it), MDF stores the
# number as given, candump the interface name.
BUSES = {".asc": ((0, 1), ("1", "2")), ".blf": ((0, 1), ("1", "2")),
         ".trc": ((0, 1), ("1", "2")), ".mf4": ((0, 1), ("0", "1")),
         ".log": (("can0", "can1"), ("can0", "can1"))}


@pytest.mark.parametrize("compression", ["", ".gz"])
@pytest.mark.parametrize("suffix", sorted(BUSES))
def test_channel_selects_one_bus(tmp_path: Path, frames, suffix: str, compression: str) -> None:
    if suffix == ".mf4":
        pytest.importorskip("asammdf")
    written, labels = BUSES[suffix]
    path, on_a = _two_buses(frames, tmp_path, suffix, written)
    if compression:
        packed = path.with_name(path.name + compression)
        packed.write_bytes(gzip.compress(path.read_bytes()))
        path = packed
    mixed, reader = read_all(path)
    assert len(mixed) == len(frames)
    assert dict(reader.channels) == {labels[0]: int(on_a.sum()), labels[1]: int((~on_a).sum())}
    for label, mask in ((labels[0], on_a), (labels[1], ~on_a)):
        got, reader = read_all(path, channel=label)
        assert len(got) == int(mask.sum())
        np.testing.assert_array_equal(got.data, frames.data[mask])
        np.testing.assert_array_equal(got.arbitration_id, frames.arbitration_id[mask])
        assert reader.channels[labels[0]] == int(on_a.sum())  # every bus still counted
    got, _ = read_all(path, channel="7")
    assert len(got) == 0


def test_channel_on_a_one_bus_format_is_refused(tmp_path: Path, frames) -> None:
    path = write(tmp_path / "ride.mcap", frames)
    with pytest.raises(ConfigError, match="holds one bus"):
        open_reader(path, channel="1")


# -- a complete last line without its newline (issue 18 item 7) -------------------------

_TRC = """;$FILEVERSION=2.1
;$STARTTIME=45000.5
;$COLUMNS=N,O,T,B,I,d,R,L,D
;
      1         0.000 DT  1      0100 Rx -  2    01 02
      2        10.000 DT  1      0200 Rx -  2    03 04
      3        20.000 RR  1      0100 Rx -  2"""


def test_trc_last_remote_frame_without_newline_is_kept(tmp_path: Path) -> None:
    # python-can's own reader returns all three frames of this file.
    path = tmp_path / "remote.trc"
    path.write_text(_TRC)
    assert len(list(can.TRCReader(str(path)))) == 3
    reader = open_reader(path)
    got = concat_batches(list(reader.batches()))
    assert len(got) == 3
    assert reader.counts == {} and reader.errors == []
    assert got.flags[-1] & 2  # FLAG_REMOTE


@pytest.mark.parametrize("cut", ["  01 0", "  01", "    2", " RR  1      01"])
def test_trc_last_line_cut_inside_is_truncated(tmp_path: Path, cut: str) -> None:
    lines = _TRC.splitlines()
    text = "\n".join(lines[:-1]) + "\n" + "      3        20.000 DT  1      0100 Rx -  2  " + cut
    if cut.startswith(" RR"):
        text = "\n".join(lines[:-1]) + "\n      3        20.000" + cut
    path = tmp_path / "cut.trc"
    path.write_text(text)
    reader = open_reader(path)
    got = concat_batches(list(reader.batches()))
    assert len(got) == 2
    assert reader.counts.get("read/truncated") == 1


def test_asc_end_triggerblock_without_newline_is_complete(tmp_path: Path, frames) -> None:
    path = write(tmp_path / "ride.asc", frames)
    path.write_text(path.read_text().rstrip("\r\n"))
    got, reader = read_all(path)
    assert len(got) == len(frames)
    assert reader.counts == {} and reader.errors == []


def test_zst_without_zstandard_says_which_extra(tmp_path: Path, frames, monkeypatch) -> None:
    # zstandard is an optional extra (motoprofile[zstd]): without it a .zst is refused
    # with what to install, and the other compressions still read.
    import sys

    path = write(tmp_path / "ride.blf", frames)
    packed = tmp_path / "ride.blf.zst"
    packed.write_bytes(COMPRESS[".zst"](path.read_bytes()))
    (tmp_path / "ride.blf.gz").write_bytes(gzip.compress(path.read_bytes()))
    monkeypatch.setitem(sys.modules, "zstandard", None)
    with pytest.raises(ConfigError, match=r"pip install 'motoprofile\[zstd\]'"):
        read_all(packed)
    assert len(read_all(tmp_path / "ride.blf.gz")[0]) == len(frames)

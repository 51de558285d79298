"""``motoprofile onboard simulate``: files of every format and a virtual bus."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import can
import numpy as np
import pytest

from motoprofile.cli import main
from onboard.can.bus_reader import BusReader
from onboard.can.formats import open_reader
from onboard.can.frames import concat_batches


def test_help(capsys) -> None:
    with pytest.raises(SystemExit):
        main(["onboard", "simulate", "--help"])
    out = capsys.readouterr().out
    for word in ("--out", "--bus", "--speed-factor", "LENGTH_M:CLASS:SPEED_MPS", "ISO 8608",
                 "examples:"):
        assert word in out


@pytest.mark.parametrize("suffix", [".blf", ".asc", ".mcap", ".log"])
def test_writes_a_readable_log(tmp_path: Path, capsys, suffix: str) -> None:
    out = tmp_path / f"r{suffix}"
    assert main(["onboard", "simulate", "--out", str(out), "--leg", "80:B:8", "--json",
                 "--start-time", "2026-05-01T08:30:00Z"]) == 0
    doc = json.loads(capsys.readouterr().out)
    reader = open_reader(out)
    frames = concat_batches(list(reader.batches()))
    assert len(frames) == doc["frames"] > 1000 and reader.counts == {}
    # 1777624200 = 2026-05-01T08:30:00Z; the first frame 0.1 ms later (Suspension latency).
    assert abs(frames.t_s[0] - 1777624200.0001) < 2e-3


def test_repeat_and_seed_are_reproducible(tmp_path: Path) -> None:
    args = ["onboard", "simulate", "--leg", "60:D:8", "--seed", "5", "--start-time",
            "2026-05-01T08:30:00Z", "--repeat", "2", "--out"]
    assert main([*args, str(tmp_path / "a.mcap")]) == 0
    assert main([*args, str(tmp_path / "b.mcap")]) == 0
    a = concat_batches(list(open_reader(tmp_path / "a.mcap").batches()))
    b = concat_batches(list(open_reader(tmp_path / "b.mcap").batches()))
    np.testing.assert_array_equal(a.data, b.data)
    ign = a.select(a.arbitration_id == 0x18FF0100)
    # Two rides: ignition goes off twice (bit 0 of VehicleStatus).
    on = ign.data[:, 0] & 1
    assert int(np.count_nonzero(np.diff(on.astype(int)) == -1)) == 2


def test_bad_arguments(tmp_path: Path, capsys) -> None:
    assert main(["onboard", "simulate", "--out", str(tmp_path / "x.blf"), "--leg",
                 "100:Z:10"]) == 2
    assert "class A..H" in capsys.readouterr().err
    assert main(["onboard", "simulate", "--out", str(tmp_path / "x.blf"), "--leg",
                 "abc"]) == 2
    assert "LENGTH_M:CLASS" in capsys.readouterr().err
    assert main(["onboard", "simulate", "--out", str(tmp_path / "x.xyz"), "--leg",
                 "50:C:8"]) == 2
    assert "use .asc .blf" in capsys.readouterr().err


def test_plays_on_a_virtual_bus_faster_than_real_time(capsys) -> None:
    reader = BusReader(lambda: can.Bus(interface="virtual", channel="sim-cli")).start()
    assert reader.wait_connected(5.0)
    t0 = time.monotonic()  # only to bound the wait below
    assert main(["onboard", "simulate", "--bus", "virtual:sim-cli", "--speed-factor", "50",
                 "--leg", "80:C:10", "--json", "--start-time", "2026-05-01T08:30:00Z"]) == 0
    doc = json.loads(capsys.readouterr().out)
    got = []
    done = threading.Event()
    while sum(len(b) for b in got) < doc["sent"] and not done.wait(0.01):
        got.append(reader.get_batch(0.2))
        if time.monotonic() - t0 > 30:
            break
    reader.stop()
    frames = concat_batches(got)
    assert doc["sent"] == doc["frames"] == len(frames)
    # Frames carry the simulated bus time, not the (50x faster) wall clock.
    assert frames.t_s[-1] - frames.t_s[0] == pytest.approx(doc["duration_s"], abs=1e-3)


def test_outputs_are_checked_first_and_written_atomically(tmp_path: Path, capsys,
                                                          monkeypatch) -> None:
    # Issue 15 item 13 for simulate: refused before simulating; an interrupted
    # write leaves no half log (it was written in place by python-can).
    for args, says in (([ "--out", str(tmp_path / "no" / "r.blf")], "does not exist"),
                       (["--out", str(tmp_path)], "is a folder"),
                       (["--out", str(tmp_path / "r.blf"), "--decoded-csv",
                         str(tmp_path / "r.blf")], "also given to --out")):
        assert main(["onboard", "simulate", *args, "--leg", "50:C:8"]) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and says in err, err
    assert list(tmp_path.iterdir()) == []
    sent = 0

    def interrupted(self, msg):
        nonlocal sent
        sent += 1
        if sent > 1000:
            raise KeyboardInterrupt
        return real(self, msg)

    real = can.BLFWriter.on_message_received
    monkeypatch.setattr(can.BLFWriter, "on_message_received", interrupted)
    assert main(["onboard", "simulate", "--out", str(tmp_path / "r.blf"), "--leg",
                 "80:C:8"]) == 130
    assert list(tmp_path.iterdir()) == []  # neither r.blf nor a temporary file

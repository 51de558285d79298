"""Decoded-signal MF4 files (written here with asammdf): channel map, units, rates, bad input."""

from __future__ import annotations

import gzip
import math
import os
import subprocess
import sys
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pytest

asammdf = pytest.importorskip("asammdf", reason="decoded MF4 needs the mf4 extra (asammdf)")
from asammdf import MDF, Signal  # noqa: E402

from onboard.can.files import classify_decoded_mf4  # noqa: E402
from onboard.can.mf4 import (  # noqa: E402
    ChannelRef,
    check_unit,
    is_bus_logging,
    is_channel_map,
    load_channel_map,
    read_mf4_signals,
)
from onboard.can.session import RideSession  # noqa: E402
from onboard.errors import ConfigError, InputError, SignalError  # noqa: E402
from onboard.pipeline import classify_signals  # noqa: E402

START = datetime(2026, 5, 1, 8, 30, tzinfo=UTC)

MAP = """\
[signals.speed_mps]
channel = "VehSpd"
scale = 0.2777777777777778
[signals.susp_front_m]
channel = "SuspTravelF"
scale = 0.001
[signals.susp_rear_m]
channel = "SuspTravelR"
scale = 0.001
unit = "mm"
[signals.lean_rad]
channel = "RollAngle"
scale = 0.017453292519943295
"""

RATES_HZ = {"VehSpd": 50.0, "SuspTravelF": 200.0, "SuspTravelR": 500.0, "RollAngle": 100.0}


def write_mf4(path: Path, ride, *, rates_hz=RATES_HZ, units=None, drop=(), start=START,
              shift_s: float = 0.0) -> Path:
    """The ride's signals as physical MF4 channels in CANape's units, each at its own rate."""
    sig = ride.signals()
    t = sig.t_s - sig.t_s[0]
    values = {"VehSpd": sig.speed_mps * 3.6, "SuspTravelF": sig.susp_front_m * 1000,
              "SuspTravelR": sig.susp_rear_m * 1000, "RollAngle": np.degrees(sig.lean_rad)}
    units = {"VehSpd": "km/h", "SuspTravelF": "mm", "SuspTravelR": "mm", "RollAngle": "deg",
             **(units or {})}
    mdf = MDF(version="4.10")
    mdf.header.start_time = start
    for name, fs in rates_hz.items():
        if name in drop:
            continue
        tk = np.arange(0.0, t[-1], 1.0 / fs)
        mdf.append([Signal(np.interp(tk, t, values[name]), tk + shift_s, name=name,
                           unit=units[name])], comment=name)
    mdf.save(path, overwrite=True)
    mdf.close()
    return path


def _classes(log):
    return [r.road_class for r in log.seconds]


def _classify(path: Path, cmap, vehicle):
    def make():
        return RideSession(None, cmap, vehicle, source_digest="d")

    return classify_decoded_mf4(path, cmap, make)


def test_channels_at_their_own_rates_classify_like_the_signals(tmp_path: Path, short_ride,
                                                              vehicle) -> None:
    (tmp_path / "map.toml").write_text(MAP)
    cmap = load_channel_map(tmp_path / "map.toml")
    path = write_mf4(tmp_path / "ride.mf4", short_ride)
    assert not is_bus_logging(path) and is_channel_map(tmp_path / "map.toml")
    result = _classify(path, cmap, vehicle)
    assert len(result.rides) == 1
    log = result.rides[0].log
    ref = classify_signals(short_ride.signals(), vehicle, vehicle_id="v", start_time=START,
                           source_digest="y")
    a, b = _classes(log), _classes(ref)
    assert sum(x is not None for x in b) >= 20
    assert abs(len(a) - len(b)) <= 1
    same = sum(x == y for x, y in zip(a, b, strict=False)) / len(b)
    assert same >= 0.95  # 50 Hz speed and 100 Hz lean resampled to 200 Hz
    assert len(log.curves) == len(ref.curves) >= 1
    # Absolute time: the file's start time plus the channel offsets.
    assert abs((log.start_time - START).total_seconds()) < 0.05
    assert math.isclose(log.distance_m, ref.distance_m, rel_tol=0.01)


def test_a_gzipped_mf4_gives_the_same_log(tmp_path: Path, short_ride, vehicle) -> None:
    (tmp_path / "map.toml").write_text(MAP)
    cmap = load_channel_map(tmp_path / "map.toml")
    path = write_mf4(tmp_path / "ride.mf4", short_ride)
    packed = tmp_path / "ride.mf4.gz"
    packed.write_bytes(gzip.compress(path.read_bytes()))
    a = _classify(path, cmap, vehicle).rides[0].log
    b = _classify(packed, cmap, vehicle).rides[0].log
    assert _classes(a) == _classes(b) and a.distance_m == b.distance_m


def test_missing_channels_are_named_with_what_the_file_has(tmp_path: Path, short_ride,
                                                           vehicle) -> None:
    (tmp_path / "map.toml").write_text(MAP.replace('"RollAngle"', '"Roll_Angle"'))
    cmap = load_channel_map(tmp_path / "map.toml")
    path = write_mf4(tmp_path / "ride.mf4", short_ride, drop=("SuspTravelR",))
    with pytest.raises(SignalError) as err:
        _classify(path, cmap, vehicle)
    text = str(err.value)
    assert "susp_rear_m: 'SuspTravelR'" in text and "lean_rad: 'Roll_Angle'" in text
    assert "did you mean 'RollAngle'" in text
    assert "its channels are RollAngle, SuspTravelF, VehSpd" in text


@pytest.mark.parametrize(("units", "match"), [
    ({"VehSpd": "m/s"}, r"scale 0.277778 does not convert m/s to m/s \(that takes scale = 1\)"),
    ({"SuspTravelR": "m"}, r"'SuspTravelR' is in 'm', the map says unit = 'mm'"),
    ({"RollAngle": "V"}, r"'V', which is no unit of lean_rad"),
])
def test_incompatible_units_are_refused(tmp_path: Path, short_ride, vehicle, units,
                                        match: str) -> None:
    (tmp_path / "map.toml").write_text(MAP)
    cmap = load_channel_map(tmp_path / "map.toml")
    path = write_mf4(tmp_path / "ride.mf4", short_ride, units=units)
    with pytest.raises(SignalError, match=match):
        _classify(path, cmap, vehicle)


def test_unit_rules() -> None:
    ref = ChannelRef("speed_mps", "v", scale=1 / 3.6)
    check_unit(ref, "km/h", "f")
    check_unit(ref, "KMH", "f")  # an alias
    check_unit(ref, "", "f")  # no unit in the file: the map is taken as it says
    with pytest.raises(SignalError):
        check_unit(ChannelRef("speed_mps", "v", scale=1.0), "km/h", "f")
    check_unit(ChannelRef("susp_front_m", "s", scale=-0.001), "mm", "f")  # sign is free
    check_unit(ChannelRef("lean_rad", "r", scale=math.pi / 180), "°", "f")


def test_a_channel_map_is_checked(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(MAP.replace('channel = "VehSpd"', 'chanel = "VehSpd"'))
    with pytest.raises(ConfigError, match=r"speed_mps\]: needs channel"):
        load_channel_map(bad)


def test_rides_are_cut_at_long_gaps(tmp_path: Path, short_ride, vehicle) -> None:
    (tmp_path / "map.toml").write_text(MAP)
    cmap = load_channel_map(tmp_path / "map.toml")
    one = MDF(write_mf4(tmp_path / "a.mf4", short_ride))
    # The same ride twice in each channel, the second an hour later (a logger paused).
    two = MDF(version="4.10")
    two.header.start_time = START
    for name in RATES_HZ:
        sig = one.get(name)
        t = np.concatenate([sig.timestamps, sig.timestamps + 3600.0])
        two.append([Signal(np.concatenate([sig.samples, sig.samples]), t, name=name,
                           unit=sig.unit)])
    two.save(tmp_path / "two.mf4", overwrite=True)
    result = _classify(tmp_path / "two.mf4", cmap, vehicle)
    assert len(result.rides) == 2
    assert result.rides[1].ride_start_s - result.rides[0].ride_start_s == pytest.approx(
        3600.0, abs=0.1)
    assert _classes(result.rides[0].log) == _classes(result.rides[1].log)


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    return subprocess.run([sys.executable, "-m", "motoprofile", "onboard", "classify", *args],
                          cwd=cwd, capture_output=True, text=True, env=env, timeout=300)


def test_cli_classifies_a_decoded_mf4_and_refuses_without_a_channel_map(tmp_path: Path,
                                                                        short_ride) -> None:
    (tmp_path / "map.toml").write_text(MAP)
    write_mf4(tmp_path / "ride.mf4", short_ride)
    ok = _cli("ride.mf4", "--signals", "map.toml", "-o", "ride.json", "--json", cwd=tmp_path)
    assert ok.returncode == 0, ok.stderr
    assert (tmp_path / "ride.json").is_file()
    bad = _cli("ride.mf4", "-o", "x.json", cwd=tmp_path)
    assert bad.returncode == 2
    assert "holds decoded signals, not CAN frames" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1 and "Traceback" not in bad.stderr


# -- bad input (issue 18 "Bad input") --------------------------------------------------

def _with_stamps(path: Path, src: Path, name: str, change) -> Path:
    """A copy of ``src`` with the time stamps of channel ``name`` changed by ``change``."""
    one = MDF(src)
    out = MDF(version="4.10")
    out.header.start_time = START
    for ch in RATES_HZ:
        sig = one.get(ch)
        t = sig.timestamps.copy()
        if ch == name:
            change(t)
        out.append([Signal(sig.samples, t, name=ch, unit=sig.unit)])
    out.save(path, overwrite=True)
    one.close()
    return path


def test_a_wild_stamp_in_one_channel_is_counted_not_stepped_through(tmp_path: Path,
                                                                    short_ride,
                                                                    vehicle) -> None:
    # One travel sample stamped 30 years on: before, the classifier stepped through
    # every 60 s window up to it (it hung); now it is dropped and counted.
    (tmp_path / "map.toml").write_text(MAP)
    cmap = load_channel_map(tmp_path / "map.toml")
    src = write_mf4(tmp_path / "ride.mf4", short_ride)

    def wild(t):
        t[-1] = 1e9

    path = _with_stamps(tmp_path / "wild.mf4", src, "SuspTravelF", wild)
    result = _classify(path, cmap, vehicle)
    assert len(result.rides) == 1
    log = result.rides[0].log
    assert log.rejected_frames.get("read/susp_front_m/bad_time") == 1
    assert _classes(log) == _classes(_classify(src, cmap, vehicle).rides[0].log)


def test_stamps_that_go_back_are_dropped_and_counted(tmp_path: Path, short_ride,
                                                     vehicle) -> None:
    (tmp_path / "map.toml").write_text(MAP)
    cmap = load_channel_map(tmp_path / "map.toml")
    src = write_mf4(tmp_path / "ride.mf4", short_ride)

    def back(t):
        t[1000:1010] = t[1000:1010] - 5.0
        t[2000] = np.nan

    path = _with_stamps(tmp_path / "back.mf4", src, "SuspTravelR", back)
    log = _classify(path, cmap, vehicle).rides[0].log
    assert log.rejected_frames.get("read/susp_rear_m/bad_time") == 11


def test_a_truncated_mf4_is_refused_in_one_line(tmp_path: Path, short_ride, vehicle) -> None:
    (tmp_path / "map.toml").write_text(MAP)
    cmap = load_channel_map(tmp_path / "map.toml")
    src = write_mf4(tmp_path / "ride.mf4", short_ride)
    cut = tmp_path / "cut.mf4"
    cut.write_bytes(src.read_bytes()[:200])
    with pytest.raises(InputError, match=r"cut.mf4: not a readable ASAM MDF file"):
        _classify(cut, cmap, vehicle)
    # asammdf's __del__ of the half-opened file used to print a traceback (fuzz finding).
    got = _cli("cut.mf4", "--signals", "map.toml", "-o", "x.json", cwd=tmp_path)
    assert got.returncode == 2
    assert got.stderr.strip().splitlines() == [
        "motoprofile: error: cut.mf4: not a readable ASAM MDF file (ValueError: "
        "'seek out of range')"]


def test_a_damaged_compressed_mf4_says_it_cannot_be_used(tmp_path: Path, short_ride,
                                                         vehicle) -> None:
    # An MF4 is read whole (asammdf seeks), so unlike a frame log it cannot be used up
    # to the damage: the message says so and where the stream broke.
    (tmp_path / "map.toml").write_text(MAP)
    cmap = load_channel_map(tmp_path / "map.toml")
    src = write_mf4(tmp_path / "ride.mf4", short_ride)
    packed = gzip.compress(src.read_bytes())
    bad = tmp_path / "ride.mf4.gz"
    bad.write_bytes(packed[:len(packed) // 2])
    with pytest.raises(InputError, match=r"compressed stream is damaged after \d+ bytes"):
        _classify(bad, cmap, vehicle)


def test_a_text_channel_is_refused(tmp_path: Path, short_ride, vehicle) -> None:
    (tmp_path / "map.toml").write_text(MAP)
    cmap = load_channel_map(tmp_path / "map.toml")
    src = MDF(write_mf4(tmp_path / "ride.mf4", short_ride))
    out = MDF(version="4.10")
    out.header.start_time = START
    for ch in RATES_HZ:
        sig = src.get(ch)
        samples = (np.array([b"fast"] * sig.samples.size) if ch == "VehSpd"
                   else sig.samples)
        out.append([Signal(samples, sig.timestamps, name=ch,
                           unit="" if ch == "VehSpd" else sig.unit,
                           encoding="utf-8" if ch == "VehSpd" else None)])
    out.save(tmp_path / "text.mf4", overwrite=True)
    with pytest.raises(SignalError, match=r"'VehSpd' holds .* values, not numbers"):
        _classify(tmp_path / "text.mf4", cmap, vehicle)


# -- a public MF4 written by a measurement tool (skipped where absent) -----------------

#: ASAP2_Demo_V171.mf4 of asammdf's own test suite (test/asammdf/gui/resources/ in
#: github.com/danielhrisca/asammdf, LGPL-3.0: not copied into this repository): a
#: 12 s MDF 4.10 recording of the ASAP2 demo ECU with channels at 10 ms and 100 ms and
#: physical units. Point MOTOPROFILE_MF4_SAMPLE at a copy to run this test.
SAMPLE = os.environ.get("MOTOPROFILE_MF4_SAMPLE", "")
SAMPLE_MAP = """\
[signals.speed_mps]
channel = "ASAM.M.SCALAR.UBYTE.RAT_FUNC.DIV_10"
scale = 0.2777777777777778
[signals.susp_front_m]
channel = "ASAM.M.SCALAR.UBYTE.FORM_X_PLUS_4"
scale = 0.001
unit = "rpm"
[signals.susp_rear_m]
channel = "ASAM.M.SCALAR.FLOAT64.IDENTICAL"
scale = 0.001
unit = "hours"
[signals.lean_rad]
channel = "ASAM.M.SCALAR.SBYTE.LINEAR_MUL_2"
scale = 0.001
unit = "m/s"
"""


@pytest.mark.skipif(not Path(SAMPLE).is_file(),
                    reason="MOTOPROFILE_MF4_SAMPLE names no file (asammdf's "
                           "ASAP2_Demo_V171.mf4)")
def test_a_public_mf4_of_a_measurement_tool_is_read(tmp_path: Path) -> None:
    (tmp_path / "map.toml").write_text(SAMPLE_MAP)
    cmap = load_channel_map(tmp_path / "map.toml")
    got = read_mf4_signals(SAMPLE, cmap)
    ref = MDF(SAMPLE)
    start = ref.header.start_time.timestamp()
    for q in cmap.quantities:
        sig = ref.get(cmap.ref(q).channel)
        t, v = got.samples[q]
        # Each channel at its own rate, absolute time, converted as the map says.
        np.testing.assert_allclose(t, sig.timestamps + start, rtol=0, atol=1e-6)
        np.testing.assert_allclose(v, sig.samples.astype(float) * cmap.ref(q).scale)
    assert got.units["speed_mps"] == "km/h"
    assert got.samples["susp_front_m"][0].size * 10 == pytest.approx(
        got.samples["speed_mps"][0].size, rel=0.01)  # 100 ms and 10 ms rasters
    # Its "hours" channel as a travel without saying so is refused, naming the unit.
    (tmp_path / "bad.toml").write_text(SAMPLE_MAP.replace('unit = "hours"\n', ""))
    with pytest.raises(SignalError, match="'hours', which is no unit of susp_rear_m"):
        read_mf4_signals(SAMPLE, load_channel_map(tmp_path / "bad.toml"))
    ref.close()

"""``motoprofile replay simulate`` on an OpenCRG road written by the official library."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from motoprofile.cli import main
from onboard.csvio import read_csv_columns, write_csv_columns
from onboard.signals import read_decoded_csv
from onboard.simulation.road import stationary_road
from onboard.vehicle import default_vehicle
from replay.crg import read_crg

pycrg = pytest.importorskip("pycrg", reason="pycrg (test-only) writes the reference CRG")


@pytest.fixture()
def track(tmp_path: Path) -> tuple[Path, Path]:
    road = stationary_road("C", 420.0, ds_m=0.02, seed=3)
    z = np.repeat(road.z_m[:, None], 3, axis=1)
    crg = tmp_path / "road.crg"
    pycrg.write(crg, z, 0.02, np.array([-1.0, 0.0, 1.0]), 0.0, mods={})
    t = np.arange(0.0, 20.0, 0.1)
    v = np.full(t.size, 20.0)
    speed = tmp_path / "speed.csv"
    write_csv_columns(speed, {"t_s": t, "s_m": 20.0 * t, "speed_mps": v})
    return crg, speed


def test_simulate_writes_a_decoded_signal_csv(track, tmp_path: Path, capsys) -> None:
    crg, speed = track
    out = tmp_path / "loads.csv"
    assert main(["replay", "simulate", str(crg), "--speed", str(speed), "-o", str(out),
                 "--fs-hz", "200"]) == 0
    assert "max F_z front" in capsys.readouterr().out
    cols = read_csv_columns(out, required=["fz_front_n", "fx_rear_n", "fs_front_n"])
    assert cols["t_s"][-1] == pytest.approx(19.9, abs=0.01)
    # Mean tyre load = static load (the road has zero mean slope on average).
    assert 1300 < np.mean(cols["fz_front_n"]) < 1650
    # Every onboard command reads it: the decoded-signal reader accepts it.
    sig = read_decoded_csv(out, fs_hz=200.0)
    assert "fz_front_n" in sig.extra and sig.n_samples > 3000


def test_a_profile_longer_than_the_road_stops_at_its_end(track, tmp_path: Path,
                                                         capsys) -> None:
    # 40 s at 20 m/s is 800 m on a 420 m road: the ride stops where the front
    # wheel reaches the end of the road, and says so.
    crg, _ = track
    t = np.arange(0.0, 40.0, 0.1)
    write_csv_columns(tmp_path / "long.csv", {"t_s": t, "s_m": 20 * t,
                                              "speed_mps": np.full(t.size, 20.0)})
    out = tmp_path / "o.csv"
    assert main(["replay", "simulate", str(crg), "--speed", str(tmp_path / "long.csv"),
                 "-o", str(out), "--fs-hz", "100"]) == 0
    assert "are not ridden" in capsys.readouterr().out
    cols = read_csv_columns(out)
    ridden = cols["s_m"][-1] - cols["s_m"][0]
    assert 415.0 < ridden + 1.525 < 420.0


@pytest.mark.parametrize("length_km", [0.6, 3.0, 8.0])
@pytest.mark.parametrize("seed", [0, 1])
def test_every_replay_track_output_simulates(tmp_path: Path, capsys, length_km: float,
                                             seed: int) -> None:
    # Issue 14, item 1: track length x speed profile x simulate. 'replay
    # track' ends each speed profile near the road's end; 'replay simulate'
    # must ride every one of them (on main the 8 km seed-0 advanced profile
    # was refused: the CSV's s_m and the integrated speed differ by 3 cm).
    from testsupport.synthetic_profiles import synthetic_profile

    from replay.riders import builtin_rider
    from replay.run import TrackOptions, write_track
    from replay.track import track_from_profile

    track = track_from_profile(synthetic_profile(length_km, seed=seed, log_km=1.5))
    riders = [builtin_rider(n) for n in ("beginner", "advanced", "expert")]
    write_track(track, riders, [0], tmp_path / "out", TrackOptions(plots=False))
    road = tmp_path / "out" / "seed-0" / "road.crg"
    length_m = read_crg(road).length_m
    wheelbase = default_vehicle().wheelbase_m
    for rider in riders:
        out = tmp_path / f"loads-{rider.name}.csv"
        speed = tmp_path / "out" / "seed-0" / f"speed-{rider.name}.csv"
        assert main(["replay", "simulate", str(road), "--speed", str(speed), "-o", str(out),
                     "--fs-hz", "100"]) == 0, capsys.readouterr().err
        cols = read_csv_columns(out, only=["t_s", "s_m", "speed_mps"])
        front_end = cols["s_m"][-1] + wheelbase
        # Never off the road, and short of its end by at most the speed
        # profile's last 0.1 s (its 10 Hz grid) at the bike's speed there.
        assert front_end <= length_m + 1e-6
        assert front_end > length_m - 0.1 * cols["speed_mps"][-1] - 0.1
        assert np.all(np.diff(cols["s_m"]) >= 0)


def test_json_is_the_ride_identity_and_the_ride(track, tmp_path: Path, capsys) -> None:
    import json

    crg, speed = track
    out = tmp_path / "loads.csv"
    assert main(["replay", "simulate", str(crg), "--speed", str(speed), "-o", str(out),
                 "--fs-hz", "200", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)  # one document, nothing else on stdout
    assert doc == {**json.loads((tmp_path / "loads.ride.json").read_text()),
                   **{k: doc[k] for k in ("output", "ride_file", "max_load_n", "lift_off_s",
                                          "not_ridden_m", "not_ridden_s")}}
    cols = read_csv_columns(out)
    assert doc["output"] == str(out) and doc["duration_s"] == pytest.approx(cols["t_s"][-1])
    assert doc["max_load_n"]["fz_front_n"] == pytest.approx(cols["fz_front_n"].max())
    assert doc["stopped_at_road_end"] is False and doc["not_ridden_m"] == 0.0


def test_format_parquet_writes_the_same_columns(track, tmp_path: Path, capsys) -> None:
    # Issue 18 item 6: the loads as Parquet, for pandas and polars users.
    pq = pytest.importorskip("pyarrow.parquet")
    crg, speed = track
    assert main(["replay", "simulate", str(crg), "--speed", str(speed), "-o",
                 str(tmp_path / "loads.csv"), "--fs-hz", "200"]) == 0
    assert main(["replay", "simulate", str(crg), "--speed", str(speed), "-o",
                 str(tmp_path / "loads.parquet"), "--fs-hz", "200"]) == 0  # by its suffix
    capsys.readouterr()
    csv = read_csv_columns(tmp_path / "loads.csv")
    table = pq.read_table(tmp_path / "loads.parquet")
    assert table.column_names == list(csv)
    assert table.schema.metadata[b"schema"] == b"motoprofile.loads/1"
    for name, values in csv.items():
        # The CSV holds 9 significant digits (%.9g), the Parquet column the float64.
        np.testing.assert_allclose(table.column(name).to_numpy(), values, rtol=1e-8,
                                   atol=1e-9)
    pd = pytest.importorskip("pandas")
    assert list(pd.read_parquet(tmp_path / "loads.parquet").columns) == list(csv)


def test_format_parquet_without_pyarrow_says_which_extra(track, tmp_path: Path, capsys,
                                                         monkeypatch) -> None:
    import sys

    crg, speed = track
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    assert main(["replay", "simulate", str(crg), "--speed", str(speed), "-o",
                 str(tmp_path / "x.csv"), "--format", "parquet"]) == 2
    err = capsys.readouterr().err
    assert "pip install 'motoprofile[parquet]'" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.csv").exists()

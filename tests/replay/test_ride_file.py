"""One ride: ``replay simulate``'s identity file and ``replay check-matrix`` refusing two rides.

Issue 14, item 5: a classified log and loads that are not one ride (log id,
vehicle fingerprint, duration, distance) must be refused with one line
saying what to do.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from motoprofile.cli import main
from onboard.csvio import read_csv_columns, write_csv_columns
from onboard.simulation.road import stationary_road
from onboard.vehicle import default_vehicle
from replay.opencrg import write_crg
from replay.ride_file import RIDE_SCHEMA, ride_file_path, sha256_file


def _road(path: Path, length_m: float = 320.0, seed: int = 3) -> Path:
    z = stationary_road("C", length_m, ds_m=0.05, seed=seed).z_m
    write_crg(path, nu=z.size, du_m=0.05, v_m=np.array([-1.0, 1.0]),
              heading_rad=lambda u0, du, n: np.zeros(n),
              profile_m=lambda start, count: z[start:start + count], max_curvature_1pm=0.0)
    return path


def _speed(path: Path, speed_mps: float, duration_s: float) -> Path:
    t = np.arange(0.0, duration_s, 0.1)
    write_csv_columns(path, {"t_s": t, "s_m": speed_mps * t,
                             "speed_mps": np.full(t.size, speed_mps)})
    return path


def _simulate(tmp: Path, name: str, speed_mps: float = 15.0, duration_s: float = 18.0,
              vehicle: Path | None = None) -> Path:
    road = _road(tmp / f"{name}.crg")
    out = tmp / f"{name}.csv"
    args = ["replay", "simulate", str(road), "--speed",
            str(_speed(tmp / f"{name}-speed.csv", speed_mps, duration_s)), "-o", str(out),
            "--fs-hz", "200"]
    assert main(args + (["--vehicle", str(vehicle)] if vehicle else [])) == 0
    return out


def _classify(loads: Path, out: Path, vehicle: Path | None = None) -> Path:
    args = ["onboard", "classify", str(loads), "-o", str(out), "--start-time",
            "2026-05-01T08:00:00Z"]
    assert main(args + (["--vehicle", str(vehicle)] if vehicle else [])) == 0
    return out


def _heavy(tmp: Path) -> Path:
    v = default_vehicle()
    path = tmp / "heavy.toml"
    path.write_text(v.replace(name="heavier bike", sprung_mass_kg=1.3 * v.sprung_mass_kg)
                    .to_toml())
    return path


def _check(loads: Path, log: Path, matrices: Path) -> list[str]:
    return ["replay", "check-matrix", str(loads), "--log", str(log), "--matrices",
            str(matrices)]


def test_simulate_writes_the_ride_identity(tmp_path: Path, capsys) -> None:
    loads = _simulate(tmp_path, "a")
    assert "a.ride.json" in capsys.readouterr().out
    doc = json.loads(ride_file_path(loads).read_text())
    cols = read_csv_columns(loads)
    assert doc["schema"] == RIDE_SCHEMA
    assert doc["loads"]["sha256"] == sha256_file(loads)
    assert doc["loads"]["samples"] == cols["t_s"].size and doc["loads"]["fs_hz"] == 200.0
    assert doc["duration_s"] == pytest.approx(cols["t_s"][-1])
    assert doc["distance_m"] == pytest.approx(15.0 * cols["t_s"][-1], rel=1e-9)
    assert doc["vehicle"] == {"name": default_vehicle().name,
                              "fingerprint": default_vehicle().fingerprint(), "file": None}
    assert doc["road"]["sha256"] == sha256_file(tmp_path / "a.crg")
    assert doc["road"]["length_m"] == pytest.approx(320.0, abs=0.05)


@pytest.fixture(scope="module")
def matrices(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("m") / "matrices"
    assert main(["replay", "damage-matrix", "-o", str(out), "--length-m", "30", "--seeds", "1",
                 "--executor", "serial", "--no-cache", "--quiet"]) == 0
    return out


def test_the_ride_classified_back_is_one_ride(tmp_path: Path, capsys, matrices: Path) -> None:
    loads = _simulate(tmp_path, "a")
    log = _classify(loads, tmp_path / "a-ride.json")
    capsys.readouterr()
    assert main(_check(loads, log, matrices)) == 0
    out, err = capsys.readouterr()
    assert out.splitlines()[0].split()[:4] == ["load", "min", "median", "max"]
    assert err == "motoprofile: one ride: the log was classified from this file; same vehicle\n"


def test_a_log_of_another_ride_is_refused(tmp_path: Path, capsys, matrices: Path) -> None:
    loads = _simulate(tmp_path, "a", duration_s=18.0)
    other = _classify(_simulate(tmp_path, "b", duration_s=12.0), tmp_path / "b-ride.json")
    capsys.readouterr()
    assert main(_check(loads, other, matrices)) == 2
    err = capsys.readouterr().err
    assert "are not one ride: the loads last" in err and "onboard classify" in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_same_duration_other_distance_is_refused(tmp_path: Path, capsys,
                                                 matrices: Path) -> None:
    # 18 s at 15 m/s and 18 s at 10 m/s: the durations agree, the distances not.
    loads = _simulate(tmp_path, "a", speed_mps=15.0)
    other = _classify(_simulate(tmp_path, "b", speed_mps=10.0), tmp_path / "b-ride.json")
    capsys.readouterr()
    assert main(_check(loads, other, matrices)) == 2
    assert "the loads cover 2" in capsys.readouterr().err


def test_the_same_ride_from_another_file_is_accepted(tmp_path: Path, capsys,
                                                     matrices: Path) -> None:
    # The log classified from another file of the same ride (here the
    # decoded signals alone, as a CAN log would give them): other bytes, so
    # another log id, but the same duration and distance.
    loads = _simulate(tmp_path, "a")
    cols = read_csv_columns(loads)
    signals = tmp_path / "signals.csv"
    write_csv_columns(signals, {k: cols[k] for k in ("t_s", "speed_mps", "susp_front_m",
                                                     "susp_rear_m", "lean_rad")})
    log = _classify(signals, tmp_path / "ride.json")
    capsys.readouterr()
    assert main(_check(loads, log, matrices)) == 0
    assert "duration and distance agree with the loads'; same vehicle" in capsys.readouterr().err


@pytest.mark.parametrize("simulated_heavy", [True, False])
def test_a_log_classified_with_another_vehicle_is_refused(tmp_path: Path, capsys,
                                                          matrices: Path,
                                                          simulated_heavy: bool) -> None:
    heavy = _heavy(tmp_path)
    loads = _simulate(tmp_path, "a", vehicle=heavy if simulated_heavy else None)
    log = _classify(loads, tmp_path / "ride.json", vehicle=None if simulated_heavy else heavy)
    capsys.readouterr()
    assert main(_check(loads, log, matrices)) == 2
    err = capsys.readouterr().err
    assert "classify it with the same vehicle" in err
    assert (f"--vehicle {heavy}" in err) == simulated_heavy
    assert ("without --vehicle" in err) == (not simulated_heavy)
    # Classified with the vehicle of the simulation, the check passes.
    log = _classify(loads, tmp_path / "ride.json", vehicle=heavy if simulated_heavy else None)
    capsys.readouterr()
    assert main(_check(loads, log, matrices)) == 0


def test_a_stale_identity_file_is_not_trusted(tmp_path: Path, capsys, matrices: Path) -> None:
    loads = _simulate(tmp_path, "a")
    cols = read_csv_columns(loads)
    cols["fz_front_n"] = cols["fz_front_n"] * 1.01  # edited after the simulation
    write_csv_columns(loads, cols)
    log = _classify(loads, tmp_path / "ride.json")
    capsys.readouterr()
    assert main(_check(loads, log, matrices)) == 0
    err = capsys.readouterr().err
    assert err.startswith("motoprofile: warning: one ride: the log was classified from this file")
    assert "vehicle not checked (a.ride.json describes another version of the file" in err


def test_equivalent_verifies_with_the_vehicle_of_the_simulation(tmp_path: Path,
                                                                capsys) -> None:
    # The verification rides the short track with a load model: it must be
    # the vehicle the loads were simulated with, or the shares compare two bikes.
    heavy = _heavy(tmp_path)
    loads = _simulate(tmp_path, "a", vehicle=heavy)
    args = ["replay", "equivalent", "--track", f"{loads}@{tmp_path / 'a.crg'}",
            "--segment-m", "15", "--p", "0.8", "-o", str(tmp_path / "short.crg")]
    capsys.readouterr()
    assert main(args) == 2
    err = capsys.readouterr().err
    assert f"was simulated with vehicle 'heavier bike' ({heavy})" in err
    assert f"--vehicle {heavy}" in err
    assert main([*args, "--vehicle", str(heavy), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["verification"]["vehicle"] == str(heavy)
    assert main([*args, "--no-verify", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["verified"] is None

"""``motoprofile onboard rider-profile`` from the command line, good and bad input.

The logs are synthetic rides of :func:`onboard.simulation.ride.scenario_ride`, whose
rider is known: 4.0 m/s^2 in curves, 1.5 m/s^2 accelerating, 2.5 m/s^2
braking, and the legs' cruising speeds.
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path

import pytest

from motoprofile.cli import main
from onboard.classified_log import (
    histograms_from_records,
    read_classified_log,
    write_classified_log,
)
from onboard.pipeline import classify_signals
from onboard.simulation.ride import Leg, scenario_ride
from onboard.vehicle import default_vehicle

G = 9.80665
# scenario_ride's defaults: lat_accel_mps2=4.0, accel_mps2=1.5, brake_mps2=2.5
LATERAL_G, ACCEL_G, BRAKE_G = 4.0 / G, 1.5 / G, 2.5 / G


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    vehicle = default_vehicle()
    out = tmp_path_factory.mktemp("logs")
    paths = []
    for seed, legs in ((1, [Leg(1000, "A", 30.0), Leg(1500, "B", 20.0, curve_radius_m=80.0)]),
                       (2, [Leg(1200, "C", 14.0, curve_radius_m=40.0), Leg(800, "D", 9.0)])):
        ride = scenario_ride(vehicle, legs, seed=seed, fs_hz=100.0)
        log = classify_signals(ride.signals(), vehicle, vehicle_id="bike-7",
                               start_time=datetime(2026, 5, seed, tzinfo=UTC),
                               source_digest=f"{seed:064x}")
        paths.append(out / f"ride{seed}.json")
        write_classified_log(paths[-1], log)
    return paths


def test_help_teaches(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["onboard", "rider-profile", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for word in ("lateral_g", "friction_g", "Eq. 4.13", "--speed-quantile", "--min-seconds",
                 "next smoother class", "examples:", "replay track"):
        assert word in out


def test_writes_the_rider_of_the_rides(logs: list[Path], tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "rider.toml"
    assert main(["onboard", "rider-profile", *map(str, logs), "-o", str(out)]) == 0
    rider = tomllib.loads(out.read_text())["rider"]
    assert rider["name"] == "bike-7"
    assert rider["lateral_g"] == pytest.approx(LATERAL_G, rel=0.05)
    assert rider["friction_g"] == pytest.approx(LATERAL_G, rel=0.05)  # the circle: the curves
    assert rider["accel_g"] == pytest.approx(ACCEL_G, rel=0.05)
    assert rider["brake_g"] == pytest.approx(BRAKE_G, rel=0.05)
    # the straight legs reach their cruising speed; both logs count
    assert rider["speed_mps"]["A"] == pytest.approx(30.0, rel=0.05)
    assert rider["speed_mps"]["D"] == pytest.approx(9.0, rel=0.05)
    text = capsys.readouterr().out
    assert "rider bike-7 from 2 logs" in text and f"wrote {out}" in text


def test_json_is_one_document_with_the_counts(logs: list[Path], tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    png = tmp_path / "gg.png"
    assert main(["onboard", "rider-profile", *map(str, logs), "--json", "--name", "tester",
                 "--min-seconds", "10", "--plot", str(png)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["name"] == "tester" and doc["output"] is None and doc["plot"] == str(png)
    assert png.stat().st_size > 10_000
    assert doc["counts"]["logs"] == 2
    assert doc["counts"]["curve_seconds"] > 30 and doc["counts"]["accel_points"] > 10
    assert doc["settings"]["min_seconds"] == 10 and doc["settings"]["quantile"] == 0.99
    assert tomllib.loads(doc["toml"])["rider"]["lateral_g"] == pytest.approx(
        doc["lateral_g"], abs=5e-4)


def test_without_output_the_toml_goes_to_stdout(logs: list[Path],
                                                capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["onboard", "rider-profile", str(logs[1]), "--quantile", "0.95"]) == 0
    doc = tomllib.loads(capsys.readouterr().out)
    assert "A" in doc["rider"]["speed_mps"]  # log 2 has no class A: A takes the top class speed


def test_bad_inputs_are_one_line_errors(logs: list[Path], tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    straight = read_classified_log(logs[0])
    seconds = tuple(replace(r, curvature_1pm=None) for r in straight.seconds)
    straight = replace(straight, seconds=seconds, curves=(),
                       histograms=histograms_from_records(seconds))
    no_curves = tmp_path / "straight.json"
    write_classified_log(no_curves, straight)
    junk = tmp_path / "junk.json"
    junk.write_text("{not json")
    cases = [
        ([str(tmp_path / "missing.json")], "no such file"),
        ([str(junk)], "not valid JSON"),
        ([str(no_curves)], "no curve seconds"),
        ([str(logs[0]), "--name", "my rider"], "rider name"),
        ([str(logs[0]), "--quantile", "1.5"], "quantile must be"),
        ([str(logs[0]), "--min-seconds", "100000"], "lower --min-seconds"),
        ([str(logs[0]), "-o", str(tmp_path / "no" / "dir" / "r.toml")], "does not exist"),
    ]
    for argv, message in cases:
        assert main(["onboard", "rider-profile", *argv]) == 2, argv
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err, (argv, err)


def test_outputs_are_checked_before_reading_and_never_overwrite_a_log(
        logs: list[Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # Issue 15 item 13, for every onboard command that writes files.
    before = logs[0].read_bytes()
    for out, says in ((logs[0], "never overwritten"), (tmp_path, "is a folder"),
                      (tmp_path / "no" / "r.toml", "does not exist")):
        assert main(["onboard", "rider-profile", *map(str, logs), "-o", str(out)]) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and says in err, err
    assert logs[0].read_bytes() == before
    assert main(["onboard", "rider-profile", *map(str, logs), "-o", str(tmp_path / "r.toml"),
                 "--plot", str(tmp_path / "r.toml")]) == 2
    assert "also given to -o" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []

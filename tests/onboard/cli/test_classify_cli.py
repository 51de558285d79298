"""``motoprofile onboard classify`` from the command line, good and bad input."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from motoprofile.cli import main
from onboard.classified_log import read_classified_log
from onboard.signals import UniformSignals, write_decoded_csv
from onboard.simulation.ride import Leg, scenario_ride
from onboard.testing import retimed_csv
from onboard.vehicle import default_vehicle


@pytest.fixture(scope="module")
def ride_csv(tmp_path_factory) -> Path:
    ride = scenario_ride(default_vehicle(), [Leg(300, "C", 12.0)], seed=2)
    path = tmp_path_factory.mktemp("ride") / "ride.csv"
    write_decoded_csv(path, ride.signals())
    return path


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_help_teaches(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["onboard", "classify", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for word in ("t_s,speed_mps,susp_front_m,susp_rear_m,lean_rad", "--vehicle", "--window-s",
                 "standstill", "compression", "examples:"):
        assert word in out


def test_classify_writes_a_valid_log(ride_csv: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "ride.json"
    assert main(["onboard", "classify", str(ride_csv), "-o", str(out), "--vehicle-id", "b7",
                 "--start-time", "2026-05-01T08:30:00Z"]) == 0
    log = read_classified_log(out)
    assert log.vehicle_id == "b7" and log.start_time.year == 2026
    classes = {r.road_class for r in log.seconds if r.road_class}
    assert classes == {"C"}
    text = capsys.readouterr().out
    assert "road classes" in text and str(out) in text


def test_json_prints_one_document(ride_csv: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "ride.json"
    assert main(["onboard", "classify", str(ride_csv), "-o", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["output"] == str(out)
    assert set(doc["classified_seconds"]) == {"C"}
    assert any("modification time" in n for n in doc["notes"])


def test_plot(ride_csv: Path, tmp_path: Path) -> None:
    png = tmp_path / "ride.png"
    assert main(["onboard", "classify", str(ride_csv), "-o", str(tmp_path / "r.json"),
                 "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_default_output_name(ride_csv: Path, tmp_path: Path) -> None:
    local = tmp_path / "a.csv"
    local.write_bytes(ride_csv.read_bytes())
    assert main(["onboard", "classify", str(local)]) == 0
    assert (tmp_path / "a.classified.json").exists()


def test_same_file_same_log_id(ride_csv: Path, tmp_path: Path) -> None:
    ids = []
    for name in ("x.json", "y.json"):
        main(["onboard", "classify", str(ride_csv), "-o", str(tmp_path / name),
              "--start-time", "2026-05-01T08:30:00Z"])
        ids.append(read_classified_log(tmp_path / name).log_id)
    assert ids[0] == ids[1]


HEADER = "t_s,speed_mps,susp_front_m,susp_rear_m,lean_rad\n"


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("", "empty"),
        (HEADER, "no data rows"),
        ("t_s,speed_mps,susp_front_m\n0,1,0.01\n", "missing"),
        (HEADER + "0,10,0.01,0.02,0\n0.005,10,0.01\n", "truncated"),
        (HEADER + "0,10,abc,0.02,0\n", "not a number"),
        (HEADER + "".join(f"{i / 200},{10},{40 + 30 * np.sin(i / 9):.3f},50,0\n"
                          for i in range(4000)), "millimetres"),
        (HEADER + "".join(f"{i / 200},{10},0.04,0.05,{20 * np.sin(i / 50):.3f}\n"
                          for i in range(4000)), "degrees"),
    ],
    ids=["empty", "header-only", "missing-columns", "truncated", "text-cell", "millimetres",
         "degrees"],
)
def test_bad_input_is_a_clear_error(tmp_path: Path, capsys, content: str, message: str) -> None:
    src = _write(tmp_path / "bad.csv", content)
    assert main(["onboard", "classify", str(src), "-o", str(tmp_path / "o.json")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("motoprofile: error:") and message in err
    assert "Traceback" not in err
    assert not (tmp_path / "o.json").exists()


def test_missing_file_and_bad_vehicle(tmp_path: Path, ride_csv: Path, capsys) -> None:
    assert main(["onboard", "classify", str(tmp_path / "nope.csv")]) == 2
    assert "no such file" in capsys.readouterr().err
    bike = _write(tmp_path / "bike.toml", "[vehicle]\nname = 'x'\nsprung_mass_kg = -1\n")
    assert main(["onboard", "classify", str(ride_csv), "--vehicle", str(bike)]) == 2
    assert "missing key" in capsys.readouterr().err
    assert main(["onboard", "classify", str(ride_csv), "--start-time", "yesterday"]) == 2
    assert "ISO 8601" in capsys.readouterr().err


def test_bad_samples_are_counted_not_fatal(tmp_path: Path) -> None:
    # NaN cells, a negative speed and time going backwards: rejected and counted.
    ride = scenario_ride(default_vehicle(), [Leg(200, "B", 10.0)], seed=4)
    sig = ride.signals()
    write_decoded_csv(tmp_path / "ok.csv", sig)
    lines = (tmp_path / "ok.csv").read_text().splitlines()
    lines[1000] = lines[1000].split(",")[0] + ",nan,0.04,0.05,0"
    lines[1500] = lines[1500].split(",")[0] + ",-3,0.04,0.05,0"
    lines.insert(2001, lines[1990])  # an old timestamp again
    src = _write(tmp_path / "bad.csv", "\n".join(lines) + "\n")
    assert main(["onboard", "classify", str(src), "-o", str(tmp_path / "o.json")]) == 0
    log = read_classified_log(tmp_path / "o.json")
    rejected = dict(log.rejected_frames)
    assert rejected.get("speed_mps/not_finite") == 1
    assert rejected.get("speed_mps/negative") == 1
    assert sum(v for k, v in rejected.items() if k.endswith("time_not_increasing")) >= 1


def test_ride_that_never_moves(tmp_path: Path, capsys) -> None:
    z = np.zeros(2000)
    write_decoded_csv(tmp_path / "still.csv", UniformSignals(
        fs_hz=200.0, t0_s=0.0, speed_mps=z, susp_front_m=z + 0.04, susp_rear_m=z + 0.05,
        lean_rad=z))
    assert main(["onboard", "classify", str(tmp_path / "still.csv"), "-o",
                 str(tmp_path / "o.json")]) == 0
    assert "never moves" in capsys.readouterr().out
    assert read_classified_log(tmp_path / "o.json").unclassified_seconds == {"standstill": 10}


# -- CAN logs (issue 4) -------------------------------------------------------------------

@pytest.fixture(scope="module")
def can_ride(tmp_path_factory) -> tuple[Path, Path]:
    """A simulated ride as BLF and its decoded-signal CSV (the same ride)."""
    d = tmp_path_factory.mktemp("can")
    assert main(["onboard", "simulate", "--out", str(d / "ride.blf"), "--decoded-csv",
                 str(d / "ride.csv"), "--leg", "300:C:12:80", "--leg", "200:E:8",
                 "--start-time", "2026-05-01T08:30:00Z", "--seed", "4"]) == 0
    return d / "ride.blf", d / "ride.csv"


def _log_classes(path: Path) -> list:
    return [r.road_class for r in read_classified_log(path).seconds]


def test_can_log_gives_the_classes_of_its_decoded_csv(can_ride, tmp_path: Path) -> None:
    blf, csv = can_ride
    assert main(["onboard", "classify", str(blf), "-o", str(tmp_path / "b.json")]) == 0
    assert main(["onboard", "classify", str(csv), "-o", str(tmp_path / "c.json"),
                 "--start-time", "2026-05-01T08:30:00Z"]) == 0
    a, b = _log_classes(tmp_path / "b.json"), _log_classes(tmp_path / "c.json")
    assert len(a) == len(b) and {"C", "E"} <= set(b)
    assert sum(x == y for x, y in zip(a, b, strict=True)) >= 0.99 * len(b)  # issue 4: 99 %
    log = read_classified_log(tmp_path / "b.json")
    assert log.start_time.isoformat().startswith("2026-05-01T08:30:00")  # from the bus clock


def test_every_python_can_format_and_the_cantools_path(can_ride, tmp_path: Path) -> None:
    import can

    blf, _ = can_ride
    ref = _log_classes_of(blf, tmp_path, [])
    for suffix in (".asc", ".log", ".trc", ".csv"):
        out = tmp_path / f"ride{suffix}"
        with can.Logger(str(out)) as w:
            for m in can.BLFReader(str(blf)):
                w.on_message_received(m)
        assert _log_classes_of(out, tmp_path, []) == ref, suffix
    assert _log_classes_of(blf, tmp_path, ["--decoder", "cantools"]) == ref


def _log_classes_of(src: Path, tmp_path: Path, extra: list[str]) -> list:
    out = tmp_path / (src.name + ".json")
    assert main(["onboard", "classify", str(src), "-o", str(out), *extra]) == 0
    return _log_classes(out)


def test_dbc_that_does_not_fit_the_map(can_ride, tmp_path: Path, capsys) -> None:
    from onboard.can.dbc import DEMO_DBC

    dbc = tmp_path / "other.dbc"
    dbc.write_text(DEMO_DBC.read_text().replace("RollAngle", "BankAngle"))
    assert main(["onboard", "classify", str(can_ride[0]), "--dbc", str(dbc),
                 "-o", str(tmp_path / "o.json")]) == 2
    err = capsys.readouterr().err
    assert "lean_rad: message 'Imu' has no signal 'RollAngle'" in err and "Traceback" not in err
    assert not (tmp_path / "o.json").exists()


def test_log_without_a_needed_signal_names_it(can_ride, tmp_path: Path, capsys) -> None:
    import can

    out = tmp_path / "nosusp.blf"
    with can.Logger(str(out)) as w:
        for m in can.BLFReader(str(can_ride[0])):
            if m.arbitration_id != 0x120:
                w.on_message_received(m)
    assert main(["onboard", "classify", str(out), "-o", str(tmp_path / "o.json")]) == 2
    err = capsys.readouterr().err
    assert "susp_front_m (message Suspension id 0x120, signal FrontTravel)" in err


def test_truncated_log_is_used_and_reported(can_ride, tmp_path: Path, capsys) -> None:
    raw = can_ride[0].read_bytes()
    cut = tmp_path / "cut.blf"
    cut.write_bytes(raw[: len(raw) * 2 // 3])
    assert main(["onboard", "classify", str(cut), "-o", str(tmp_path / "o.json"),
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert any("truncated" in n for n in doc["notes"])
    assert doc["seconds"] > 20
    empty = tmp_path / "empty.blf"
    empty.write_bytes(raw[:200])
    assert main(["onboard", "classify", str(empty), "-o", str(tmp_path / "e.json")]) == 2
    assert "no CAN frames" in capsys.readouterr().err


def test_directory_of_rotated_recordings(can_ride, tmp_path: Path) -> None:
    from onboard.can.formats import open_reader
    from onboard.can.mcap_format import McapRecorder

    rec = McapRecorder(tmp_path / "rec", max_s=15.0)
    for batch in open_reader(can_ride[0]).batches():
        rec.on_frames(batch)
    rec.stop()
    assert len(rec.files) >= 3
    ref = _log_classes_of(can_ride[0], tmp_path, [])
    assert _log_classes_of(tmp_path / "rec", tmp_path, []) == ref


# -- hostile input: bounded time and memory, one-line errors (issue 15 items 11-14) --------

UNIX_S = 1_700_000_000.0  # 2023-11-14T22:13:20Z


def _hostile(ride_csv: Path, d: Path, case: str) -> tuple[list[str], Path | None]:
    """The arguments of one case of issue 15 item 11/12 and its input file."""
    n = len(ride_csv.read_text().splitlines()) - 1
    if case == "last-row-1e300":
        src = d / "far.csv"
        src.write_text(ride_csv.read_text() + "1e300,10,0.04,0.05,0\n")
    elif case == "fs-1e9":
        return [str(ride_csv), "--fs-hz", "1e9", "-o", str(d / "o.json")], None
    elif case == "dev-zero":
        return ["/dev/zero", "-o", str(d / "o.json")], None
    else:
        fn = {"unix-us": lambda i, t: (UNIX_S + t) * 1e6,
              "unix-ns": lambda i, t: (UNIX_S + t) * 1e9,
              "glitch-row": lambda i, t: UNIX_S if i == n // 2 else t,
              "week-gap": lambda i, t: t + (7 * 86400.0 if i > n // 2 else 0.0),
              "gap-1e7": lambda i, t: t + (1e7 if i > n // 2 else 0.0)}[case]
        src = retimed_csv(ride_csv, d / f"{case}.csv", fn)
    return [str(src), "-o", str(d / "o.json"), "--json"], src


@pytest.mark.parametrize(("case", "rc", "logs", "says"), [
    ("last-row-1e300", 2, 0, "is not a time"),  # hung for ever (item 11)
    ("unix-us", 0, 1, "microseconds"),  # MemoryError tracebacks (item 12) ...
    ("unix-ns", 0, 1, "nanoseconds"),
    ("glitch-row", 0, 1, "clock glitch"),
    ("week-gap", 0, 2, "2 rides"),
    ("gap-1e7", 0, 2, "2 rides"),  # ... OOM-killed at 22 GB
    ("fs-1e9", 2, 0, "--fs-hz"),
    ("dev-zero", 2, 0, "not a regular file"),
], ids=lambda x: x if isinstance(x, str) and not x.startswith(("is", "--")) else "")
def test_issue_15_inputs_finish_in_bounded_time_and_memory(ride_csv: Path, tmp_path: Path,
                                                           limited, case, rc, logs,
                                                           says) -> None:
    args, _ = _hostile(ride_csv, tmp_path, case)
    got = limited(["onboard", "classify", *args], cwd=tmp_path)
    assert got.clean and got.returncode == rc, got.why()
    written = sorted(tmp_path.glob("o*.json"))
    assert len(written) == logs
    for path in written:
        log = read_classified_log(path)  # valid: the fleet's own validator
        assert log.duration_s < 100.0  # the gap is not in any log
    assert says in (got.stderr if rc else got.stdout)
    if logs == 2:
        doc = json.loads(got.stdout)
        assert [r["output"] for r in doc["rides"]] == [str(tmp_path / "o.ride-1.json"),
                                                      str(tmp_path / "o.ride-2.json")]
        assert doc["output"] == doc["rides"][0]["output"]
        starts = [read_classified_log(p).start_time for p in written]
        assert (starts[1] - starts[0]).total_seconds() > 86400 * 0.9  # their real distance
        assert len({read_classified_log(p).log_id for p in written}) == 2


def test_unix_time_in_us_gives_the_same_log_as_seconds(ride_csv: Path, tmp_path: Path) -> None:
    s = retimed_csv(ride_csv, tmp_path / "s.csv", lambda i, t: UNIX_S + t)
    us = retimed_csv(ride_csv, tmp_path / "us.csv", lambda i, t: (UNIX_S + t) * 1e6)
    for src in (s, us):
        assert main(["onboard", "classify", str(src), "-o", str(src.with_suffix(".json"))]) == 0
    a, b = (read_classified_log(p.with_suffix(".json")) for p in (s, us))
    assert a.start_time == b.start_time.replace(microsecond=a.start_time.microsecond)
    assert [r.road_class for r in a.seconds] == [r.road_class for r in b.seconds]


def _one_line_error(capsys, *words: str) -> None:
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and err.startswith("motoprofile: error:"), err
    for w in words:
        assert w in err, err


def test_output_into_a_missing_folder_or_onto_a_folder_is_refused(ride_csv: Path,
                                                                  tmp_path: Path,
                                                                  capsys) -> None:
    # Item 13: both were tracebacks.
    assert main(["onboard", "classify", str(ride_csv), "-o",
                 str(tmp_path / "no" / "such" / "o.json")]) == 2
    _one_line_error(capsys, "does not exist", "mkdir -p")
    assert main(["onboard", "classify", str(ride_csv), "-o", str(tmp_path)]) == 2
    _one_line_error(capsys, "is a folder")
    assert main(["onboard", "classify", str(ride_csv), "-o", str(tmp_path / "o.json"),
                 "--plot", str(tmp_path / "nope" / "p.png")]) == 2
    _one_line_error(capsys, "--plot", "does not exist")
    assert list(tmp_path.iterdir()) == []


def test_output_that_is_the_input_is_refused(ride_csv: Path, tmp_path: Path, capsys) -> None:
    # Item 13: -o equal to the input overwrote the input CSV.
    src = tmp_path / "ride.csv"
    src.write_bytes(ride_csv.read_bytes())
    before = src.read_bytes()
    (tmp_path / "sub").mkdir()
    link = tmp_path / "sub" / "same.csv"
    os.link(src, link)
    for out in (src, Path("ride.csv"), tmp_path / "sub" / ".." / "ride.csv", link):
        cwd = os.getcwd()
        os.chdir(tmp_path)
        try:
            assert main(["onboard", "classify", str(src), "-o", str(out)]) == 2
        finally:
            os.chdir(cwd)
        _one_line_error(capsys, "never overwritten")
    assert src.read_bytes() == before
    assert main(["onboard", "classify", str(src), "-o", str(tmp_path / "o.json"),
                 "--plot", str(tmp_path / "o.json")]) == 2
    _one_line_error(capsys, "also given to -o")


def test_an_interrupted_write_leaves_no_half_file(ride_csv: Path, tmp_path: Path, capsys,
                                                  monkeypatch) -> None:
    # Item 13: outputs are written to a temporary file and renamed.
    out = tmp_path / "o.json"
    out.write_text("the old log\n")

    def disk_full(*_a, **_k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", disk_full)
    assert main(["onboard", "classify", str(ride_csv), "-o", str(out)]) == 2
    _one_line_error(capsys, "cannot write", "No space left")
    assert out.read_text() == "the old log\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.json"]  # no temporary left


def test_vehicle_id_the_fleet_would_refuse_is_refused_at_once(ride_csv: Path, tmp_path: Path,
                                                              capsys) -> None:
    # Item 14: the fleet's rule (onboard.classified_log.vehicle_id_problem), where it is given.
    for bad in ("../../x", "a/b", ".", "..", "x\ny", ""):
        assert main(["onboard", "classify", str(ride_csv), "--vehicle-id", bad,
                     "-o", str(tmp_path / "o.json")]) == 2
        _one_line_error(capsys, "--vehicle-id")
    assert not (tmp_path / "o.json").exists()
    assert main(["onboard", "classify", str(ride_csv), "--vehicle-id", "bike-0042",
                 "-o", str(tmp_path / "o.json")]) == 0

"""``motoprofile replay equivalent`` from the command line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from motoprofile.cli import main

TABLE = ("track,segment,length_m,fz_front_n,fx_front_n\n"
         "A,0,15,5,1\nA,1,15,1,1\nA,2,15,3,2\nB,0,15,0.5,4\nB,1,15,0.5,0.2\n")


def _table(tmp_path: Path, text: str = TABLE) -> Path:
    path = tmp_path / "d.csv"
    path.write_text(text)
    return path


def test_json_shape(tmp_path: Path, capsys) -> None:
    assert main(["replay", "equivalent", "--damage", str(_table(tmp_path)), "--p", "0.8",
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    # docs/architecture.md §5.1:
    # {"selected": [{"track", "segment"}], "segments", "length_m", "d_comp", "optimal"}
    assert doc["selected"] == [{"track": "A", "segment": "0"}, {"track": "A", "segment": "2"},
                               {"track": "B", "segment": "0"}]
    assert (doc["segments"], doc["length_m"], doc["d_comp"], doc["optimal"]) == (3, 45.0, 15.5,
                                                                                 True)
    assert doc["loads"]["fz_front_n"]["share"] == pytest.approx(8.5 / 10.0)


def test_per_load_share_and_text(tmp_path: Path, capsys) -> None:
    assert main(["replay", "equivalent", "--damage", str(_table(tmp_path)), "--p", "0.5",
                 "--p", "fz_front_n=0.9"]) == 0
    out = capsys.readouterr().out
    assert "proven optimal" in out and "fz_front_n  0.900" in out


@pytest.mark.parametrize(("text", "args", "message"), [
    (TABLE, ["--p", "1.5"], "(0, 1]"),
    (TABLE, ["--p", "fz_rear_n=0.5"], "no load 'fz_rear_n'"),
    (TABLE, ["--p", "fz_front_n=0.5"], "no share for ['fx_front_n']"),
    (TABLE.replace("A,1,15,1,1", "A,1,15,,1"), ["--p", "0.5"], "missing values"),
    (TABLE.replace("A,1,15,1,1", "A,1,15,-1,1"), ["--p", "0.5"], ">= 0"),
    (TABLE.replace("fx_front_n\n", "fx_front_n\n").replace("B,1,15,0.5,0.2", "B,1,15"),
     ["--p", "0.5"], "truncated"),
    ("segment,track,length_m,x\n", ["--p", "0.5"], "must start with track,segment,length_m"),
    ("track,segment,length_m,x,y\nA,0,1,0,1\nA,1,1,0,2\n", ["--p", "0.5"], "zero total damage"),
])
def test_bad_input(tmp_path: Path, capsys, text: str, args: list[str], message: str) -> None:
    assert main(["replay", "equivalent", "--damage", str(_table(tmp_path, text)), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_from_simulated_tracks_to_a_shortened_crg(tmp_path: Path, capsys) -> None:
    # Two simulated tracks (class B then D, and class C), cut into 15 m
    # segments; the selection is written as one OpenCRG road that the
    # official C library loads with check=True.
    import numpy as np

    pycrg = pytest.importorskip("pycrg", reason="pycrg (test-only) checks the written CRG")
    from onboard.csvio import write_csv_columns
    from replay.road import ClassLayout, RoadGenerator, RoadSettings

    specs = []
    for name, bounds, classes in (("t1", [0.0, 150.0, 320.0], [1, 3]), ("t2", [0.0, 320.0], [2])):
        layout = ClassLayout(boundaries_m=np.array(bounds), class_index=np.array(classes))
        z = RoadGenerator(layout, RoadSettings(method="fft", ds_m=0.05), seed=7).elevation_m()
        folder = tmp_path / name
        folder.mkdir()
        pycrg.write(folder / "road.crg", np.repeat(z[:, None], 2, axis=1), 0.05,
                    np.array([-1.0, 1.0]), 0.0, mods={})
        t = np.arange(0.0, 20.0, 0.1)
        write_csv_columns(folder / "speed.csv", {"t_s": t, "s_m": 15.0 * t,
                                                 "speed_mps": np.full(t.size, 15.0)})
        assert main(["replay", "simulate", str(folder / "road.crg"), "--speed",
                     str(folder / "speed.csv"), "-o", str(folder / "loads.csv")]) == 0
        specs += ["--track", f"{folder / 'loads.csv'}@{folder / 'road.crg'}"]
    capsys.readouterr()
    short = tmp_path / "short.crg"
    assert main(["replay", "equivalent", *specs, "--segment-m", "15", "--p", "0.9",
                 "-o", str(short), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["optimal"] and 0 < doc["segments"] < 40
    # The rough D part of t1 (150-300 m, segments 10-19) carries the most
    # damage per segment: nearly all of it is kept, far fewer of t1's
    # smooth B segments (0-9).
    t1 = [int(k["segment"]) for k in doc["selected"] if k["track"] == "t1"]
    rough, smooth = sum(k >= 10 for k in t1), sum(k < 10 for k in t1)
    assert rough >= 9 and smooth < rough
    assert all(v["share"] >= 0.9 for v in doc["loads"].values())
    ds = pycrg.DataSet.open(str(short), check=True)
    u_min, u_max = ds.u_range()
    # One run-in and one run-out for the whole road, joins only between
    # pieces (thesis Fig. 3.12's flat pieces around every segment are gone).
    w = doc["written"]
    assert (u_max - u_min) == pytest.approx(doc["written_length_m"], abs=1e-6)
    assert doc["written_length_m"] == pytest.approx(
        w["selected_m"] + w["joins_m"] + w["run_in_m"] + w["run_out_m"], abs=1e-6)
    assert doc["written_length_m"] < doc["segments"] * 15.0 + (doc["segments"] + 1) * 10.0
    assert set(doc["verified"]) == set(doc["p"])
    # At constant speed the longitudinal forces do not vary (exactly, since load model
    # version 3): they have zero damage on these tracks, so the damage table leaves them
    # out (replay.equivalent.segment_damage) and the vertical loads keep the promise.
    assert doc["verification"]["kept"] and not doc["repair"]["rounds"]
    assert not {"fx_front_n", "fx_rear_n"} & set(doc["verified"])
    for load in ("fz_front_n", "fz_rear_n", "fs_front_n", "fs_rear_n"):
        assert doc["verified"][load]["share"] >= 0.85


def test_track_needs_segment_length(tmp_path: Path, capsys) -> None:
    (tmp_path / "l.csv").write_text("s_m,fz_front_n\n0,1\n1,2\n")
    assert main(["replay", "equivalent", "--track", str(tmp_path / "l.csv"), "--p", "0.9"]) == 2
    assert "--segment-m" in capsys.readouterr().err


@pytest.mark.parametrize(("args", "message"), [
    (["--damage", "D", "-o", "s.crg"], "-o needs --track"),
    (["--damage", "D", "--verify"], "--verify rides the written short track"),
    (["--track", "L", "--segment-m", "15", "-o", "s.crg", "--join-m", "0"], "--join-m > 0"),
    (["--track", "L", "--segment-m", "15", "-o", "s.crg", "--join-accel-mps2", "-1"],
     "--join-accel-mps2 must be > 0"),
    (["--track", "L", "--segment-m", "15", "-o", "s.crg"], "has no speed_mps column"),
])
def test_short_track_options_are_checked_first(tmp_path: Path, capsys, args: list[str],
                                               message: str) -> None:
    (tmp_path / "l.csv").write_text("s_m,fz_front_n\n0,1\n1,2\n2,1\n3,3\n")
    paths = {"D": str(_table(tmp_path)), "L": f"{tmp_path / 'l.csv'}@{tmp_path / 'r.crg'}"}
    argv = [paths.get(a, a) for a in args]
    assert main(["replay", "equivalent", *argv, "--p", "0.9"]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_with_o_the_selection_minimises_the_written_road(tmp_path: Path, capsys) -> None:
    # One simulated track, class C then E then C (600 m): the thesis' rule
    # (--objective segments) takes the fewest 5 m segments wherever they lie;
    # with -o the default minimises the written road, joins included, so it
    # never writes a longer road and never needs more joins.
    import numpy as np

    from onboard.csvio import write_csv_columns
    from replay.opencrg import write_crg
    from replay.road import ClassLayout, RoadGenerator, RoadSettings

    layout = ClassLayout(boundaries_m=np.array([0.0, 200.0, 400.0, 600.0]),
                         class_index=np.array([2, 4, 2]))
    z = RoadGenerator(layout, RoadSettings(method="fft", ds_m=0.05), seed=3).elevation_m()
    road = tmp_path / "road.crg"
    write_crg(road, nu=z.size, du_m=0.05, v_m=np.array([-1.0, 1.0]),
              heading_rad=lambda u0, du, n: np.zeros(n),
              profile_m=lambda start, count: z[start:start + count], max_curvature_1pm=0.0)
    t = np.arange(0.0, 40.0, 0.1)
    write_csv_columns(tmp_path / "speed.csv", {"t_s": t, "s_m": 14.0 * t,
                                               "speed_mps": np.full(t.size, 14.0)})
    assert main(["replay", "simulate", str(road), "--speed", str(tmp_path / "speed.csv"),
                 "-o", str(tmp_path / "loads.csv")]) == 0
    docs = {}
    for objective in ("segments", None):
        capsys.readouterr()
        extra = ["--objective", objective] if objective else []
        assert main(["replay", "equivalent", "--track",
                     f"{tmp_path / 'loads.csv'}@{road}", "--segment-m", "5", "--p", "0.9",
                     "-o", str(tmp_path / f"short-{objective}.crg"), "--json",
                     "--repair", "0", *extra]) == 0
        docs[objective or "written"] = json.loads(capsys.readouterr().out)
    thesis, written = docs["segments"], docs["written"]
    assert thesis["objective"]["minimised"] == "segments"
    assert written["objective"]["minimised"] == "written"
    assert written["objective"]["join_cost_m"] > 5.0  # a wheelbase plus the 5 m fade
    assert thesis["objective"]["pieces"] == thesis["written"]["pieces"]
    assert written["objective"]["pieces"] == written["written"]["pieces"]
    assert written["segments"] >= thesis["segments"]  # the thesis' count is the least
    assert written["written"]["pieces"] < thesis["written"]["pieces"]
    assert written["written_length_m"] < thesis["written_length_m"]
    assert all(v["share"] >= 0.9 for v in written["loads"].values())

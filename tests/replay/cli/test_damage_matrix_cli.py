"""``motoprofile replay damage-matrix`` writes matrices the fleet imports."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from motoprofile.cli import main
from onboard.damage_matrix import read_damage_matrix


def test_writes_one_file_per_load_and_statistic(tmp_path: Path, capsys) -> None:
    out = tmp_path / "m"
    assert main(["replay", "damage-matrix", "-o", str(out), "--length-m", "30", "--seeds", "1",
                 "--executor", "serial", "--no-cache", "--quiet"]) == 0
    assert "4 loads x 96 cells" in capsys.readouterr().out
    for load in ("fz_front_n", "fz_rear_n", "fs_front_n", "fs_rear_n"):
        m = read_damage_matrix(out / f"{load}.json")
        assert m.load == load and m.kind == "vertical" and m.statistic == "median"
        assert read_damage_matrix(out / f"{load}.max.json").statistic == "max"
    assert (out / "matrices.png").stat().st_size > 5000


def test_every_file_says_its_statistic_and_import_gets_all_three(tmp_path: Path,
                                                                 capsys) -> None:
    # Issue 14, item 2: 'fleet matrices import OUT/*.json' must store the
    # median, min and max of every load whatever --statistic chose; each
    # file says which statistic it holds (the fleet keys on that, not on
    # the file name).
    out = tmp_path / "m"
    assert main(["replay", "damage-matrix", "-o", str(out), "--length-m", "30", "--seeds", "1",
                 "--executor", "serial", "--no-cache", "--quiet", "--statistic", "max"]) == 0
    capsys.readouterr()
    held = {}
    for path in out.glob("*.json"):
        doc = json.loads(path.read_text())
        assert doc["statistic"] in ("median", "min", "max")
        held.setdefault(doc["load"], set()).add(doc["statistic"])
        stem = path.name.removesuffix(".json")
        named = stem.partition(".")[2] or "max"  # <load>.json holds --statistic
        assert doc["statistic"] == named, path.name
    assert held == {load: {"median", "min", "max"}
                    for load in ("fz_front_n", "fz_rear_n", "fs_front_n", "fs_rear_n")}
    assert "fleet matrices import OUT/*.json' stores all three" in " ".join(
        _help(capsys, ["replay", "damage-matrix", "--help"]).split())


def test_json_is_one_document_with_files_cells_and_nulls(tmp_path: Path, capsys) -> None:
    out = tmp_path / "m"
    assert main(["replay", "damage-matrix", "-o", str(out), "--length-m", "30", "--seeds", "1",
                 "--executor", "serial", "--no-cache", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)  # nothing else on stdout
    assert doc["import"] == f"motoprofile fleet matrices import {out}/*.json"
    assert {f["path"] for f in doc["files"]} == {str(p) for p in out.glob("*.json")}
    assert doc["cells"]["cells"] == 96 and doc["cells"]["simulated"] == 96
    for load, entry in doc["loads"].items():
        m = read_damage_matrix(entry["files"]["median"])
        assert m.load == load
        assert entry["values"]["median"] == [list(r) for r in m.values]
        nulls = [(doc["rows"][i], doc["speed_bins_mps"][j]) for i, r in enumerate(m.values)
                 for j, x in enumerate(r) if x is None]
        assert entry["null_cells"] == len(nulls) > 0
        assert [(n["class"], n["speed_mps"]) for n in entry["nulls"]] == nulls
        assert read_damage_matrix(entry["file"]).statistic == "median"


def _help(capsys, argv: list[str]) -> str:
    with pytest.raises(SystemExit):
        main(argv)
    return capsys.readouterr().out


def test_every_replay_command_has_json(capsys) -> None:
    # Issue 14, item 7: the README says every command has --json.
    from motoprofile.cli import build_parser

    parser = build_parser()
    replay = next(a for a in parser._subparsers._group_actions[0].choices["replay"]._actions
                  if a.__class__.__name__ == "_SubParsersAction")
    names = sorted(replay.choices)
    assert {"track", "simulate", "damage-matrix", "check-matrix", "equivalent"} <= set(names)
    for name in names:
        assert "--json" in _help(capsys, ["replay", name, "--help"]), name


def test_bad_limit(tmp_path: Path, capsys) -> None:
    assert main(["replay", "damage-matrix", "-o", str(tmp_path), "--service-limit", "fz=x",
                 "--executor", "serial", "--no-cache"]) == 2
    assert "LOAD=newtons" in capsys.readouterr().err


def test_check_matrix_cli(tmp_path: Path, capsys) -> None:
    import numpy as np

    from onboard.csvio import write_csv_columns
    from replay.loads import LoadModel, simulate_loads
    from replay.road import ClassLayout, RoadGenerator, RoadSettings

    out = tmp_path / "m"
    main(["replay", "damage-matrix", "-o", str(out), "--length-m", "60", "--seeds", "1",
          "--executor", "serial", "--no-cache", "--quiet"])
    # the other kinds share the folder (their loads have other names, issue 20): the
    # check pairs the class x speed histogram with the vertical matrices only
    main(["replay", "damage-matrix", "--kind", "longitudinal", "-o", str(out), "--seeds", "1",
          "--executor", "serial", "--no-cache", "--quiet"])
    layout = ClassLayout(boundaries_m=np.array([0.0, 500.0]), class_index=np.array([1]))
    z = RoadGenerator(layout, RoadSettings(method="fft"), seed=1).elevation_m()
    res = simulate_loads(LoadModel.default(), np.arange(z.size) * 0.05, z,
                         np.array([0.0, 30.0]), np.array([15.0, 15.0]), out_fs_hz=200.0)
    write_csv_columns(tmp_path / "loads.csv", res.columns)
    assert main(["onboard", "classify", str(tmp_path / "loads.csv"), "-o",
                 str(tmp_path / "ride.json")]) == 0
    capsys.readouterr()
    assert main(["replay", "check-matrix", str(tmp_path / "loads.csv"), "--log",
                 str(tmp_path / "ride.json"), "--matrices", str(out)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:4] == ["load", "min", "median", "max"]
    medians = {x.split()[0]: float(x.split()[2]) for x in lines[1:]}
    assert set(medians) == {"fz_front_n", "fz_rear_n", "fs_front_n", "fs_rear_n"}
    assert all(0.2 < q < 2.0 for q in medians.values())


def test_check_matrix_reads_what_each_file_says_it_holds(tmp_path: Path) -> None:
    from replay.cli.check_matrix import _read_matrices
    from replay.errors import ReplayError

    out = tmp_path / "m"
    main(["replay", "damage-matrix", "-o", str(out), "--length-m", "30", "--seeds", "1",
          "--executor", "serial", "--no-cache", "--quiet", "--statistic", "min"])
    got = _read_matrices(out)
    # fz_front_n.json holds the min (--statistic min): it is not taken for the median.
    assert {s: m.statistic for s, m in got["fz_front_n"].items()} == {
        "median": "median", "min": "min", "max": "max"}
    assert got["fz_front_n"]["median"].values == read_damage_matrix(
        out / "fz_front_n.median.json").values
    doc = json.loads((out / "fz_front_n.max.json").read_text())
    doc["statistic"] = "median"  # a max matrix that says it is the median
    (out / "fz_front_n.copy.json").write_text(json.dumps(doc))
    with pytest.raises(ReplayError, match="both hold the median matrix of fz_front_n"):
        _read_matrices(out)


def test_lateral_and_longitudinal_kinds(tmp_path: Path, capsys) -> None:
    # Issue 20: --kind lateral fills exactly the 78 cells J(i) of thesis Table 5.2,
    # --kind longitudinal the 11 x 12 acceleration x speed cells; the kinds' load names
    # differ so they can share one folder.
    out = tmp_path / "m"
    base = ["replay", "damage-matrix", "-o", str(out), "--seeds", "1", "--executor", "serial",
            "--no-cache"]
    assert main([*base, "--kind", "lateral", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["kind"] == "lateral" and len(doc["rows"]) == 12
    assert set(doc["loads"]) == {"fy_front_n", "fy_rear_n", "fz_front_n_lateral",
                                 "fz_rear_n_lateral", "fs_front_n_lateral", "fs_rear_n_lateral"}
    fy = read_damage_matrix(out / "fy_front_n.json")
    assert fy.kind == "lateral" and int(fy.service_mask().sum()) == 78
    assert doc["loads"]["fy_front_n"]["null_cells"] == 0  # the 66 outside J(i) are no nulls
    assert sum(x is not None for row in doc["counted_s"] for x in row) == 78
    assert main([*base, "--kind", "longitudinal", "--quiet"]) == 0
    assert "6 loads x 132 longitudinal cells" in capsys.readouterr().out
    assert read_damage_matrix(out / "fx_rear_n.json").kind == "longitudinal"
    assert (out / "matrices-lateral.png").exists() and (out / "matrices-longitudinal.png").exists()
    assert main([*base, "--kind", "lateral", "--service-limit", "fz_front_n=5000"]) == 2
    err = capsys.readouterr().err
    assert "fz_front_n, which the lateral matrices do not have" in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err

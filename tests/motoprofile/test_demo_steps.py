"""The demo is a command group like the others, and its steps are the library calls the
commands make (issue 19, item 6): each step gives what its command gives, on the same input.

These tests fail where a step drifts from its command (another default, another file)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from motoprofile.cli import _GROUPS, build_parser, main
from motoprofile.demo import steps

pycrg = pytest.importorskip("pycrg", reason="pycrg (test-only) writes the road")


@pytest.fixture(scope="module")
def track(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A 320 m road, class B then D, and a 15 m/s speed profile over it."""
    from onboard.csvio import write_csv_columns
    from replay.road import ClassLayout, RoadGenerator, RoadSettings

    folder = tmp_path_factory.mktemp("track")
    layout = ClassLayout(boundaries_m=np.array([0.0, 150.0, 320.0]), class_index=np.array([1, 3]))
    z = RoadGenerator(layout, RoadSettings(method="fft", ds_m=0.05), seed=7).elevation_m()
    pycrg.write(folder / "road.crg", np.repeat(z[:, None], 2, axis=1), 0.05,
                np.array([-1.0, 1.0]), 0.0, mods={})
    t = np.arange(0.0, 20.0, 0.1)
    write_csv_columns(folder / "speed.csv", {"t_s": t, "s_m": 15.0 * t,
                                             "speed_mps": np.full(t.size, 15.0)})
    return folder / "road.crg", folder / "speed.csv"


def test_the_demo_registers_like_the_other_groups() -> None:
    from motoprofile.demo.cli import register, run

    assert _GROUPS[-1] == "motoprofile.demo.cli" and callable(register)
    args = build_parser().parse_args(["demo", "--customers", "2"])
    assert args._run is run and args.customers == 2


def _same_text(a: str, b: str, path_a: Path, path_b: Path) -> None:
    assert a.replace(str(path_a), "OUT") == b.replace(str(path_b), "OUT")


def test_track_loads_is_replay_simulate(track, tmp_path: Path, capsys) -> None:
    road, speed = track
    by_cli, by_step = tmp_path / "cli" / "loads.csv", tmp_path / "step" / "loads.csv"
    by_cli.parent.mkdir()
    by_step.parent.mkdir()
    assert main(["replay", "simulate", str(road), "--speed", str(speed), "-o", str(by_cli),
                 "--fs-hz", "200"]) == 0
    cli_out = capsys.readouterr().out
    steps.track_loads(road, speed, by_step, fs_hz=200.0)
    step_out = capsys.readouterr().out
    assert "max F_z front" in step_out
    _same_text(cli_out, step_out, by_cli, by_step)
    assert by_cli.read_bytes() == by_step.read_bytes()
    ride_cli = json.loads(by_cli.with_suffix(".ride.json").read_text())
    ride_step = json.loads(by_step.with_suffix(".ride.json").read_text())
    assert ride_cli == ride_step  # the same ride identity: loads, road, speed, vehicle


def test_classify_loads_is_onboard_classify(track, tmp_path: Path, capsys) -> None:
    road, speed = track
    loads = tmp_path / "loads.csv"
    steps.track_loads(road, speed, loads, fs_hz=200.0)
    assert main(["onboard", "classify", str(loads), "-o", str(tmp_path / "cli.json")]) == 0
    capsys.readouterr()
    steps.classify_loads(loads, tmp_path / "step.json")
    assert capsys.readouterr().out == ""  # the demo keeps classify's summary to itself
    cli_doc = json.loads((tmp_path / "cli.json").read_text())
    step_doc = json.loads((tmp_path / "step.json").read_text())
    assert cli_doc == step_doc and cli_doc["seconds"]  # same file, same start, same log id


def test_equivalent_track_is_replay_equivalent(track, tmp_path: Path, capsys) -> None:
    road, speed = track
    (tmp_path / "cli").mkdir()
    (tmp_path / "step").mkdir()
    docs = {}
    for how in ("cli", "step"):
        loads = tmp_path / how / "loads.csv"
        steps.track_loads(road, speed, loads, fs_hz=200.0)
        short = tmp_path / how / "equivalent.crg"
        if how == "cli":
            capsys.readouterr()
            assert main(["replay", "equivalent", "--track", f"{loads}@{road}", "--segment-m",
                         "15", "--p", "0.9", "-o", str(short), "--json",
                         "--time-limit-s", "60"]) == 0
            text = capsys.readouterr().out
        else:
            doc = steps.equivalent_track(loads, road, short, tmp_path / how / "equivalent.json")
            text = (tmp_path / how / "equivalent.json").read_text()
            assert json.loads(text) == doc
        # the track is named by the folder of its loads (cli, step), the files by their paths
        text = text.replace(str(tmp_path / how), "OUT").replace(f'"track": "{how}"',
                                                                '"track": "TRACK"')
        docs[how] = json.loads(text)
        docs[how].pop("solve_s")
    assert docs["cli"] == docs["step"]
    assert docs["cli"]["verification"]["kept"] is not None and docs["cli"]["segments"] >= 1
    assert (tmp_path / "cli" / "equivalent.crg").read_bytes() == (
        tmp_path / "step" / "equivalent.crg").read_bytes()


def test_matrix_cache_is_the_commands(tmp_path: Path, monkeypatch) -> None:
    from replay.matrix_files import default_cache_dir

    monkeypatch.setenv("MOTOPROFILE_CACHE", str(tmp_path / "c"))
    assert default_cache_dir() == tmp_path / "c" / "damage-cells"
    assert default_cache_dir(tmp_path / "d") == tmp_path / "d" / "damage-cells"
    monkeypatch.delenv("MOTOPROFILE_CACHE")
    assert default_cache_dir() == Path.home() / ".cache" / "motoprofile" / "damage-cells"

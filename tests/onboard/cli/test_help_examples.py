"""The examples of ``onboard simulate --help`` and ``onboard classify --help`` do what they say.

Issue 14 item 6: ``onboard simulate --leg 800:E:8:60``, the example in its
own help, gave "curves: none". Every example is read from the help text
itself, run in order in one folder (later ones use the files of earlier
ones, as a user would) and held to the claim in the comment under it. The
bus example is run as two processes in ``test_run_cli.py``.
"""

from __future__ import annotations

import json
import shlex
import shutil
from importlib import resources
from pathlib import Path

import pytest

from motoprofile.cli import main
from onboard.can.dbc import DEMO_DBC, DEMO_SIGNAL_MAP
from onboard.classified_log import read_classified_log


def help_examples(command: str, capsys) -> list[tuple[list[str], str]]:
    """(argv after 'motoprofile', the comment lines under it) of each example."""
    with pytest.raises(SystemExit):
        main(["onboard", command, "--help"])
    text = capsys.readouterr().out
    lines = text[text.index("\nexamples"):].splitlines()[1:]
    out: list[tuple[list[str], str]] = []
    pending = ""
    for line in lines:
        s = line.strip()
        if s.startswith("motoprofile ") or pending:
            pending += s.rstrip("\\") + " "
            if not s.endswith("\\"):
                out.append((shlex.split(pending)[1:], ""))
                pending = ""
        elif s.startswith("#") and out:
            out[-1] = (out[-1][0], (out[-1][1] + " " + s.lstrip("# ")).strip())
    return out


def _classes(path: Path) -> set[str]:
    return {r.road_class for r in read_classified_log(path).seconds if r.road_class}


def _curves(path: Path) -> int:
    return len(read_classified_log(path).curves)


@pytest.mark.slow
def test_simulate_and_classify_examples_do_what_the_help_says(tmp_path: Path, capsys,
                                                              monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    sim = help_examples("simulate", capsys)
    assert len(sim) == 3
    for argv, claim in sim:
        if "--bus" in argv:
            assert "another shell" in claim  # run as two processes in test_run_cli.py
            continue
        assert main(argv) == 0, argv
        out = Path(argv[argv.index("--out") + 1])
        capsys.readouterr()
        assert main(["onboard", "classify", str(out), "-o", f"{out}.json"]) == 0
        # "classify gives B, C, D, 3 curves" / "classify gives C, E and curves"
        said = claim.split("classify gives ")[1]
        expected = {c for c in said.replace(",", " ").split() if c in tuple("ABCDEFGH")}
        assert _classes(Path(f"{out}.json")) >= expected, (argv, claim)
        n_curves = _curves(Path(f"{out}.json"))
        if "3 curves" in said:
            assert n_curves == 3, argv
        else:
            assert "curves" in said and n_curves >= 1, argv  # issue 14 item 6
    capsys.readouterr()

    # classify's examples use these, as its help says.
    Path("bike.toml").write_text(
        resources.files("onboard").joinpath("data/default_vehicle.toml").read_text("utf-8"))
    shutil.copy(DEMO_DBC, "bike.dbc")
    shutil.copy(DEMO_SIGNAL_MAP, "bike-map.toml")
    Path("recording").mkdir()
    assert main(["onboard", "simulate", "--out", "recording/ride-20260501T083000Z-0001.mcap",
                 "--start-time", "2026-05-01T08:30:00Z"]) == 0
    capsys.readouterr()
    examples = help_examples("classify", capsys)
    assert len(examples) == 6
    for argv, claim in examples:
        for stale in Path().glob("*.json"):
            stale.unlink()
        assert main(argv) == 0, argv
        stdout = capsys.readouterr().out
        if "a batch: " in claim:  # issue 18: every file's log, and the summary table
            said = claim.split("a batch: ")[1].split(", a summary")[0].split(" and ")
            assert "files classified                       2" in stdout
            for written in map(Path, said):
                assert {"B", "C", "D"} <= _classes(written), written
            continue
        if "-o" in argv:
            written = Path(argv[argv.index("-o") + 1])
        else:
            written = Path(claim.split("writes ")[-1]) if "writes " in claim else (
                Path(claim.split(": ")[1].split(",")[0]))
        assert written.exists(), (argv, claim)
        log = read_classified_log(written)
        assert {"B", "C", "D"} <= _classes(written), argv
        if "3 curves" in claim or "same classes" in claim or "same log" in claim:
            assert len(log.curves) == 3, argv
        if "--vehicle-id" in argv:
            assert log.vehicle_id == "bike-0042"
            assert log.start_time.isoformat().startswith("2026-05-01T08:30:00")
        if "--plot" in argv:
            assert Path("ride.png").read_bytes()[:4] == b"\x89PNG"
        if "--json" in argv:
            assert json.loads(stdout)["output"] == str(written)

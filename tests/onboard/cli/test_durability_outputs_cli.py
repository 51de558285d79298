"""``onboard damage --sn-curve``, ``onboard rainflow --matrix``, ``onboard crossings``.

The contracts of docs/architecture.md §5 "Exact shapes that scripts rely on", and bad
input: one line, exit 2.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from motoprofile.cli import main
from onboard.csvio import write_csv_columns
from onboard.durability import (
    EXAMPLE_PART,
    SNCurve,
    level_crossings,
    load_part,
    miner_damage,
    rainflow,
)

PART = """\
[sn_curve]
amplitude_at_knee = {sd}
cycles_at_knee = 1e6
slope = 4
{extra}
"""


@pytest.fixture
def ride(tmp_path: Path) -> Path:
    """100 s at 20 m/s (2 km), 100 Hz."""
    rng = np.random.default_rng(1)
    t = np.arange(10_000) / 100.0
    fz = 1500.0 + 300.0 * rng.standard_normal(len(t))
    path = tmp_path / "loads.csv"
    write_csv_columns(path, {"t_s": t, "speed_mps": np.full(len(t), 20.0), "fz_front_n": fz,
                             "fx_front_n": 0.3 * fz - 450.0})
    return path


def _part(tmp_path: Path, sd: float = 400.0, extra: str = "") -> Path:
    p = tmp_path / "part.toml"
    p.write_text(PART.format(sd=sd, extra=extra))
    return p


def _json(argv, capsys):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_damage_with_sn_curve_and_target_km(ride, tmp_path, capsys):
    doc = _json(["onboard", "damage", str(ride), "--signal", "fz_front_n", "--sn-curve",
                 str(_part(tmp_path)), "--target-km", "50000", "--json"], capsys)
    (entry,) = doc["loads"]
    # The pseudo-damage part of the document is as before.
    assert {"signal", "damage", "n_cycles", "max_amplitude", "equivalent_amplitude"} <= set(entry)
    assert set(entry["miner"]) == {"elementary", "original", "haibach"}
    assert {"target_km", "ride_km", "damage_at_target", "life_km"} <= set(entry["life"])
    x = np.loadtxt(ride, delimiter=",", skiprows=1, usecols=2)
    want = miner_damage(rainflow(x).cycles("repeated"), SNCurve(400.0, 1e6, 4.0))
    assert entry["miner"] == {"elementary": want.elementary, "original": want.original,
                              "haibach": want.haibach}
    life = entry["life"]
    # 100 s at 20 m/s: 2 km (trapezoids over 9999 steps of 0.01 s = 99.99 s).
    assert life["ride_km"] == pytest.approx(1.9998, rel=1e-12)
    assert life["target_km"] == 50000.0
    assert life["damage_at_target"] == pytest.approx(want.haibach * 50000 / 1.9998, rel=1e-12)
    assert life["life_km"] == pytest.approx(1.9998 / want.haibach, rel=1e-12)
    assert life["rule"] == "haibach"


def test_damage_target_h(ride, tmp_path, capsys):
    doc = _json(["onboard", "damage", str(ride), "--signal", "fz_front_n", "--sn-curve",
                 str(_part(tmp_path)), "--target-h", "1000", "--json"], capsys)
    life = doc["loads"][0]["life"]
    hb = doc["loads"][0]["miner"]["haibach"]
    assert life["ride_h"] == pytest.approx(99.99 / 3600, rel=1e-12)
    assert life["damage_at_target"] == pytest.approx(hb * 1000 / (99.99 / 3600), rel=1e-12)
    assert life["life_h"] == pytest.approx(99.99 / 3600 / hb, rel=1e-12)


def test_damage_table_shows_the_life(ride, capsys):
    assert main(["onboard", "damage", str(ride), "--signal", "fz_front_n", "--sn-curve",
                 str(EXAMPLE_PART), "--target-km", "50000"]) == 0
    out = capsys.readouterr().out
    assert "elementary" in out and "haibach" in out and "life km" in out


def test_the_help_example_runs(ride, capsys):
    # --sn-curve example: the shipped illustrative part, as the help shows it.
    doc = _json(["onboard", "damage", str(ride), "--signal", "fz_front_n", "--sn-curve",
                 "example", "--target-km", "50000", "--json"], capsys)
    assert doc["sn_curve"]["file"] == str(EXAMPLE_PART)
    knee = load_part(EXAMPLE_PART).sn_curve.amplitude_at_knee
    assert doc["sn_curve"]["amplitude_at_knee"] == knee


@pytest.mark.parametrize("bins", [8, 64])
def test_rainflow_from_to_matrix_json(ride, capsys, bins):
    doc = _json(["onboard", "rainflow", str(ride), "--signal", "fz_front_n", "--matrix",
                 "from-to", "--bins", str(bins), "--json"], capsys)
    assert {"cycles", "residue", "damage", "beta", "residue_method", "matrix"} == set(doc)
    m = doc["matrix"]
    assert m["kind"] == "from-to" and len(m["edges"]) == bins + 1
    x = np.loadtxt(ride, delimiter=",", skiprows=1, usecols=2)
    assert m["edges"][0] == x.min() and m["edges"][-1] == x.max()
    c = rainflow(x).cycles("repeated")
    h, _, _ = np.histogram2d(c.from_value, c.to_value, bins=(m["edges"], m["edges"]),
                             weights=c.count)
    assert m["counts"] == h.tolist()


def test_rainflow_range_mean_matrix_json_and_half_residue(ride, capsys):
    doc = _json(["onboard", "rainflow", str(ride), "--signal", "fz_front_n", "--matrix",
                 "range-mean", "--bins", "16", "--residue", "half", "--json"], capsys)
    m = doc["matrix"]
    assert m["kind"] == "range-mean" and len(m["range_edges"]) == len(m["mean_edges"]) == 17
    x = np.loadtxt(ride, delimiter=",", skiprows=1, usecols=2)
    c = rainflow(x).cycles("half")
    h, _, _ = np.histogram2d(c.range, c.mean, bins=(m["range_edges"], m["mean_edges"]),
                             weights=c.count)
    assert m["counts"] == h.tolist()
    assert m["range_edges"][0] == 0.0 and m["range_edges"][-1] == x.max() - x.min()


def test_rainflow_without_matrix_is_unchanged(ride, capsys):
    doc = _json(["onboard", "rainflow", str(ride), "--signal", "fz_front_n", "--json"], capsys)
    assert set(doc) == {"cycles", "residue", "damage", "beta", "residue_method"}


def test_rainflow_matrix_files(ride, tmp_path, capsys):
    png, csv = tmp_path / "rfm.png", tmp_path / "rfm.csv"
    assert main(["onboard", "rainflow", str(ride), "--signal", "fz_front_n", "--matrix",
                 "range-mean", "--bins", "64", "-o", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "wrote" in capsys.readouterr().out
    assert main(["onboard", "rainflow", str(ride), "--signal", "fz_front_n", "--matrix",
                 "from-to", "--bins", "4", "-o", str(csv)]) == 0
    rows = csv.read_text().splitlines()
    assert rows[0] == "from_lower,from_upper,to_lower,to_upper,cycles"
    assert len(rows) == 1 + 16
    total = sum(float(r.split(",")[4]) for r in rows[1:])
    x = np.loadtxt(ride, delimiter=",", skiprows=1, usecols=2)
    assert total == rainflow(x).cycles("repeated").total_count


def test_crossings_json(ride, capsys):
    doc = _json(["onboard", "crossings", str(ride), "--signal", "fz_front_n", "--levels", "32",
                 "--json"], capsys)
    assert {"signal", "levels", "up_crossings"} <= set(doc)
    x = np.loadtxt(ride, delimiter=",", skiprows=1, usecols=2)
    lo, hi = x.min(), x.max()
    np.testing.assert_allclose(doc["levels"], lo + (hi - lo) * (np.arange(32) + 0.5) / 32,
                               rtol=0, atol=0)
    # The contract's rule, sample by sample.
    want = [int(np.sum((x[:-1] < lv) & (lv <= x[1:]))) for lv in doc["levels"]]
    assert doc["up_crossings"] == want
    assert doc["up_crossings"] == level_crossings(x, 32).up.tolist()


def test_crossings_plot(ride, tmp_path):
    png = tmp_path / "lc.png"
    assert main(["onboard", "crossings", str(ride), "--signal", "fz_front_n", "-o",
                 str(png)]) == 0
    assert png.stat().st_size > 1000


def _bad(argv, capsys, *words):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for w in words:
        assert w in err, (w, err)


@pytest.mark.parametrize("extra, sd, words", [
    ("", -400.0, ["amplitude_at_knee", "> 0"]),
    ("slope_after_knee = -1", 400.0, ["slope_after_knee"]),
    ('unit = "kN"', 0.4, ["kN", "fz_front_n is in N", "400"]),
    ('unit = "Nm"', 400.0, ["N m", "fz_front_n is in N"]),
])
def test_bad_part_files(ride, tmp_path, capsys, extra, sd, words):
    _bad(["onboard", "damage", str(ride), "--signal", "fz_front_n", "--sn-curve",
          str(_part(tmp_path, sd, extra))], capsys, *words)


def test_missing_keys_and_negative_slope(ride, tmp_path, capsys):
    p = tmp_path / "p.toml"
    p.write_text("[sn_curve]\namplitude_at_knee = 1.0\n")
    _bad(["onboard", "damage", str(ride), "--sn-curve", str(p)], capsys, "cycles_at_knee",
         "slope")
    p.write_text("[sn_curve]\namplitude_at_knee = 1.0\ncycles_at_knee = 1e6\nslope = -5\n")
    _bad(["onboard", "damage", str(ride), "--sn-curve", str(p)], capsys, "slope")


def test_target_needs_what_it_needs(ride, tmp_path, capsys):
    _bad(["onboard", "damage", str(ride), "--target-km", "100"], capsys, "--sn-curve")
    nospeed = tmp_path / "nospeed.csv"
    write_csv_columns(nospeed, {"t_s": np.arange(5.0), "fz_front_n": np.array([0, 2, 0, 3, 0.])})
    _bad(["onboard", "damage", str(nospeed), "--sn-curve", str(_part(tmp_path)),
          "--target-km", "100"], capsys, "speed_mps", "--target-h")
    _bad(["onboard", "damage", str(ride), "--sn-curve", str(_part(tmp_path)),
          "--target-km", "-3"], capsys, "> 0")


@pytest.mark.parametrize("command", [
    ["rainflow", "--matrix", "from-to"], ["crossings"]])
def test_constant_empty_and_nan_signals(tmp_path, capsys, command):
    const = tmp_path / "const.csv"
    write_csv_columns(const, {"t_s": np.arange(4.0), "fz_front_n": np.full(4, 1500.0)})
    _bad(["onboard", command[0], str(const), "--signal", "fz_front_n", *command[1:]], capsys,
         "constant")
    nan = tmp_path / "nan.csv"
    write_csv_columns(nan, {"t_s": np.arange(4.0), "fz_front_n": np.array([1.0, np.nan, 3, 1])})
    _bad(["onboard", command[0], str(nan), "--signal", "fz_front_n", *command[1:]], capsys,
         "NaN")
    empty = tmp_path / "empty.csv"
    write_csv_columns(empty, {"t_s": np.arange(3.0), "fz_front_n": np.full(3, np.nan)})
    _bad(["onboard", command[0], str(empty), "--signal", "fz_front_n", "--nan", "omit",
          *command[1:]], capsys, "empty")


def test_constant_signal_damage_has_an_infinite_life(tmp_path, capsys):
    const = tmp_path / "const.csv"
    write_csv_columns(const, {"t_s": np.arange(4.0), "speed_mps": np.full(4, 10.0),
                              "fz_front_n": np.full(4, 1500.0)})
    assert main(["onboard", "damage", str(const), "--sn-curve", str(_part(tmp_path)),
                 "--target-km", "100", "--json"]) == 0
    cap = capsys.readouterr()
    entry = json.loads(cap.out)["loads"][0]
    assert entry["miner"] == {"elementary": 0.0, "original": 0.0, "haibach": 0.0}
    assert entry["life"]["life_km"] is None and entry["life"]["damage_at_target"] == 0.0
    assert "no cycles" in cap.err


def test_matrix_option_errors(ride, capsys):
    _bad(["onboard", "rainflow", str(ride), "--signal", "fz_front_n", "-o", "x.png"], capsys,
         "--matrix")
    _bad(["onboard", "rainflow", str(ride), "--signal", "fz_front_n", "--matrix", "from-to",
          "--bins", "0"], capsys, "--bins")
    _bad(["onboard", "crossings", str(ride), "--signal", "fz_front_n", "--levels", "0"], capsys,
         "--levels")


@pytest.mark.parametrize("command, words", [
    ("damage", ["--sn-curve", "Miner", "haibach", "--target-km", "--sn-curve example"]),
    ("rainflow", ["--matrix", "histogram2d", "range-mean", "-o rfm.png"]),
    ("crossings", ["DIN 45667", "x[i] < L <= x[i+1]", "(k + 0.5) / N", "--levels 64"]),
])
def test_help_teaches(command, words, capsys):
    with pytest.raises(SystemExit):
        main(["onboard", command, "--help"])
    out = capsys.readouterr().out
    for w in words:
        assert w in out, w


def test_nan_and_empty_name_the_file_and_column(tmp_path, capsys):
    nan = tmp_path / "nan.csv"
    write_csv_columns(nan, {"t_s": np.arange(4.0), "speed_mps": np.ones(4),
                            "fz_front_n": np.array([1.0, np.nan, 3, 1])})
    part = _part(tmp_path)
    _bad(["onboard", "damage", str(nan), "--sn-curve", str(part)], capsys,
         f"{nan}: column fz_front_n: sample 1 is NaN", "--nan omit")
    empty = tmp_path / "empty.csv"
    write_csv_columns(empty, {"t_s": np.arange(3.0), "speed_mps": np.ones(3),
                              "fz_front_n": np.full(3, np.nan)})
    _bad(["onboard", "damage", str(empty), "--sn-curve", str(part), "--nan", "omit"], capsys,
         "fz_front_n has no samples")


def test_load_spectrum_files(ride, tmp_path, capsys):
    from onboard.durability import load_spectrum

    csv, png = tmp_path / "spectrum.csv", tmp_path / "spectrum.png"
    assert main(["onboard", "damage", str(ride), "--signal", "fz_front_n", "--sn-curve",
                 str(_part(tmp_path)), "--target-km", "1000", "--spectrum", str(csv)]) == 0
    rows = [r.split(",") for r in csv.read_text().splitlines()]
    assert rows[0] == ["signal", "amplitude", "cumulative_cycles"]
    x = np.loadtxt(ride, delimiter=",", skiprows=1, usecols=2)
    want = load_spectrum(rainflow(x).cycles("repeated"), 1000 / 1.9998)
    assert [float(r[1]) for r in rows[1:]] == want.amplitude.tolist()
    np.testing.assert_allclose([float(r[2]) for r in rows[1:]], want.cumulative_cycles,
                               rtol=1e-12)
    assert main(["onboard", "damage", str(ride), "--spectrum", str(png)]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG"
    capsys.readouterr()
    _bad(["onboard", "damage", str(ride), "--spectrum", str(tmp_path / "s.txt")], capsys,
         ".png")

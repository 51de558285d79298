"""The demo report's durability section: plots made, the life table right."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from motoprofile.report import durability_section
from onboard.csvio import write_csv_columns
from onboard.durability import EXAMPLE_PART, collect, load_part, ride_distance_m


def test_durability_section(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    n = 20_000
    t = np.arange(n) * 0.005
    cols = {"t_s": t, "speed_mps": np.full(n, 25.0),
            "fz_front_n": 1500 + 600 * rng.standard_normal(n),
            "fx_front_n": -300 * np.abs(rng.standard_normal(n)),
            "fz_rear_n": 1700 + 500 * rng.standard_normal(n),
            "fx_rear_n": np.zeros(n)}  # constant: left out of the spectra
    csv = tmp_path / "loads-expert.csv"
    write_csv_columns(csv, cols)
    plots = tmp_path / "plots"
    plots.mkdir()
    page = durability_section(csv, plots, target_km=50_000.0)
    for name in ("spectra.png", "rainflow.png"):
        assert (plots / name).read_bytes()[:4] == b"\x89PNG"
    assert page.count("data:image/png;base64,") == 2
    assert "fx_rear_n" not in page.split("Eq. 3.3")[1].split("</p>")[0]
    part = load_part(EXAMPLE_PART)
    miner = collect(cols["fz_front_n"], sn_curve=part.sn_curve).miner
    ride_km = ride_distance_m(t, cols["speed_mps"]) / 1000
    for rule in ("elementary", "original", "haibach"):
        d = miner.by_rule(rule)
        row = page.split(f"<td>Miner {rule}</td>")[1].split("</tr>")[0]
        assert f"<td>{d:.4g}</td>" in row
        assert f"<td>{d * 50_000 / ride_km:.3g}</td>" in row
        assert f"<td>{ride_km / d:,.0f}</td>" in row
        assert ("passes" if d * 50_000 / ride_km < 1 else "fails") in row
    assert "illustrative" in page


def test_histogram_plot_draws_the_longitudinal_histogram_beside_the_others(
        tmp_path: Path) -> None:
    # Issue 20: the report shows the design-relevant customer's three histograms
    import matplotlib.image

    from fleet.testing import make_log
    from motoprofile.report import _histogram_plot

    h = make_log("bike-1", 0, 300, seed=2).histograms
    profile = {"histograms": {"vertical": h.vertical.to_json(), "lateral": h.lateral.to_json()}}
    _histogram_plot(tmp_path / "two.png", profile)
    _histogram_plot(tmp_path / "three.png", profile, h.longitudinal.to_json())
    two = matplotlib.image.imread(tmp_path / "two.png")
    three = matplotlib.image.imread(tmp_path / "three.png")
    assert two.shape[1] == 1100 and three.shape[1] == 1650  # 5.5 in per panel at 100 dpi

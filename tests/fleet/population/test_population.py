"""Monte Carlo population (issue 9): analytic quantiles, reproducibility, bootstrap coverage.

Reference values: thesis Table 4.6 (vertical damage scores) via
tests/onboard/test_damage_matrix.py; normal-distribution values from
scipy.special.ndtr (standard normal CDF); the bootstrap identity and
coverage from the binomial distribution of order statistics.
"""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.special import ndtr
from scipy.stats import binom
from testsupport.population_reference import customer_histograms, customer_scores

from fleet.errors import FleetConfigError
from fleet.population.bootstrap import bootstrap_ordinals, quantile_interval, resample_ordinals
from fleet.population.personas import load_personas, parse_personas
from fleet.population.report import build_report, report_json
from fleet.population.sampling import (
    curvature_row_probabilities,
    curve_speed_bins,
    draw_population,
    expected_histograms,
    speed_bin_probabilities,
)
from fleet.population.scores import score_population, top_persona_shares
from fleet.services.ranking import nearest_rank
from onboard.damage_matrix import DamageMatrix, damage_scores
from onboard.histograms import SPEED_BINS_MPS, lateral_row_index, lateral_valid_cells

from ...onboard.test_damage_matrix import TABLE_4_6, lateral_values

Z_95 = 1.6448536269514722  # standard normal 0.95 quantile
REPO = Path(__file__).resolve().parents[3]


def table_4_6() -> DamageMatrix:
    return DamageMatrix.from_array("fz_front_n", "vertical", TABLE_4_6, source="thesis Table 4.6")


def lateral() -> DamageMatrix:
    return DamageMatrix.from_array("fy_front_n", "lateral", lateral_values())


def solo(**over: Any) -> dict[str, Any]:
    """One persona without any scatter: A and B half the distance each, at 20 and 12 m/s."""
    p: dict[str, Any] = {
        "share": 1.0,
        "distance": {"median_km": 10000, "sigma": 0},
        "classes": {"share": {"A": 0.5, "B": 0.5}},
        "speed": {"A": {"mean_mps": 20, "sd_mps": 0}, "B": {"mean_mps": 12, "sd_mps": 0}},
        "rider": {"lateral_g": 0.36},
        "curves": {"time_share": 0.2, "median_curvature_1pm": 9.81 / 20**2, "sigma": 0},
    }
    for k, v in over.items():
        p[k] = v
    return {"persona": {"solo": p}}


# ---------------------------------------------------------------- analytic values


def test_one_persona_without_scatter_gives_the_analytic_quantiles() -> None:
    # By hand (Eq. 4.2): 5,000 km on A at 20 m/s = 250,000 s in cell (A, 20) with
    # d = 0.25 (Table 4.6); 5,000 km on B at 12 m/s -> bin 10 m/s, so 500,000 s in
    # (B, 10) with d = 1.00: d_tot = 62,500 + 500,000 = 562,500 per year.
    # Lateral (Eq. 5.6): 20 % of the 750,000 s in curves of 0.0245 1/m (row 3, 1 g
    # at 20 m/s); the beginner's curve speed sqrt(0.36 g / c) = 12 m/s -> bin 10 m/s:
    # 150,000 s in cell (3, 1), whose test value is i + j = 4: 600,000.
    ps = parse_personas(solo(), "solo.toml")
    pop = draw_population(ps, 1000, seed=3)
    scores = score_population(pop, [table_4_6(), lateral()], chunk_size=300)
    report = build_report(pop, scores, [(table_4_6(), "t"), (lateral(), "t")],
                          [50.0, 95.0, 100.0], replicates=200)
    for load, expected in zip(report.loads, (562_500.0, 600_000.0), strict=True):
        for p in load.percentiles:
            assert p.damage_score == pytest.approx(expected, rel=1e-12)
            assert p.ci_low == pytest.approx(expected, rel=1e-12)
            assert p.ci_high == pytest.approx(expected, rel=1e-12)
        assert load.uncovered_s == 0.0 and load.top_shares == {"solo": 1.0}
    per_km = build_report(pop, scores, [(table_4_6(), "t")], [95.0], per_1000_km=True,
                          replicates=0)
    assert per_km.loads[0].percentiles[0].damage_score == pytest.approx(56_250.0, rel=1e-12)
    assert per_km.loads[0].percentiles[0].ci_low is None


def test_lognormal_distance_gives_the_lognormal_quantile() -> None:
    # Only the yearly distance scatters: d_tot = D / 20 m/s * 0.25 (cell A, 20 m/s), so
    # the P95 score is 0.25 / 20 * median * exp(sigma z_0.95). The sample quantile's
    # relative sd is sqrt(p (1 - p) / N) sigma / phi(z) = 0.75 % at N = 20,000
    # (asymptotic normality of sample quantiles, Serfling 1980, Thm 2.3.3); allow 4 sd.
    doc = solo(distance={"median_km": 8000, "sigma": 0.5}, classes={"share": {"A": 1.0}})
    pop = draw_population(parse_personas(doc, "t"), 20_000, seed=11)
    scores = score_population(pop, [table_4_6()])
    p = build_report(pop, scores, [(table_4_6(), "t")], [95.0]).loads[0].percentiles[0]
    true = 0.25 / 20.0 * 8e6 * math.exp(0.5 * Z_95)
    phi = math.exp(-Z_95**2 / 2) / math.sqrt(2 * math.pi)
    rel_sd = math.sqrt(0.95 * 0.05 / 20_000) * 0.5 / phi
    assert p.damage_score == pytest.approx(true, rel=4 * rel_sd)
    assert p.ci_low is not None and p.ci_high is not None
    assert p.ci_low < p.damage_score < p.ci_high
    # the interval's half-width is about 1.96 sd of the sample quantile
    assert (p.ci_high - p.ci_low) / 2 / true == pytest.approx(1.96 * rel_sd, rel=0.35)


def test_speed_bin_probabilities_by_hand() -> None:
    ref = speed_bin_probabilities(20.0, 5.0)
    # N(20, 5): bin 20 m/s is 17.5 .. 22.5 m/s = Phi(0.5) - Phi(-0.5), of the moving
    # time (faster than 2.5 m/s: 1 - Phi(-3.5))
    assert ref[3] == pytest.approx((ndtr(0.5) - ndtr(-0.5)) / (1 - ndtr(-3.5)), rel=1e-12)
    assert ref.sum() == pytest.approx(1.0, rel=1e-12)
    # standstill below 2.5 m/s is removed and the rest renormalised
    slow = speed_bin_probabilities(5.0, 5.0)
    assert slow[0] == pytest.approx((ndtr(0.5) - ndtr(-0.5)) / (1 - ndtr(-0.5)), rel=1e-12)
    # the rider's v(r) cap of 17 m/s lies in bin 15 m/s (12.5 .. 17.5): every second
    # faster than 12.5 m/s is ridden in that bin
    capped = speed_bin_probabilities(20.0, 5.0, 17.0)
    assert capped[2] == pytest.approx((1 - ndtr(-1.5)) / (1 - ndtr(-3.5)), rel=1e-12)
    assert capped[3:].sum() == 0
    assert speed_bin_probabilities(30.0, 0.0, 17.0).tolist() == [0, 0, 1] + [0] * 9
    # above 62.5 m/s: the last bin
    assert speed_bin_probabilities(70.0, 0.0)[-1] == 1.0


def test_curvature_rows_and_curve_speeds() -> None:
    rows = curvature_row_probabilities(0.01, 0.6)
    assert rows.sum() == pytest.approx(1.0, rel=1e-12)
    # the median's row holds the mass between the geometric-mean row bounds around it
    i = int(lateral_row_index(0.01))
    c = np.asarray([9.81 / v**2 for v in SPEED_BINS_MPS])
    hi, lo = math.sqrt(c[i - 1] * c[i]), math.sqrt(c[i] * c[i + 1])
    assert rows[i] == pytest.approx(ndtr(math.log(hi / 0.01) / 0.6)
                                    - ndtr(math.log(lo / 0.01) / 0.6), rel=1e-12)
    # Eq. 4.12 with g_th = 1 g is the diagonal of Table 5.2; 0.36 g: v * 0.6
    assert curve_speed_bins(1.0).tolist() == list(range(12))
    assert curve_speed_bins(0.36).tolist() == [int((0.6 * v - 2.5) // 5) for v in SPEED_BINS_MPS]


# ---------------------------------------------------------------- the sampler


def test_vectorised_sampler_equals_the_per_customer_reference() -> None:
    pop = draw_population(load_personas(), 400, seed=5)
    vertical, lat = expected_histograms(pop)
    for k in range(0, 400, 7):
        v_ref, l_ref = customer_histograms(pop, k)
        np.testing.assert_allclose(vertical[k], v_ref, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(lat[k], l_ref, rtol=1e-12, atol=1e-9)
    matrices = [table_4_6(), lateral()]
    scores = score_population(pop, matrices, chunk_size=64)
    # the ranking's maths, matrix by matrix (Eq. 4.2 / 5.6 with null cells uncovered)
    for j, (m, counts) in enumerate(zip(matrices, (vertical, lat), strict=True)):
        ref_s = damage_scores(counts, m)
        np.testing.assert_allclose(scores.damage_score[:, j], ref_s.damage_score, rtol=1e-12)
        np.testing.assert_allclose(scores.uncovered_s[:, j], ref_s.uncovered_s, rtol=1e-12)
        np.testing.assert_allclose(scores.counted_s[:, j], ref_s.counted_s, rtol=1e-12)
    for k in (0, 123, 399):
        ref = customer_scores(pop, k, matrices)
        np.testing.assert_allclose(scores.damage_score[k], [s for s, _ in ref], rtol=1e-12)
        np.testing.assert_allclose(scores.uncovered_s[k], [u for _, u in ref], rtol=1e-12)


def test_histograms_keep_distance_time_and_valid_cells() -> None:
    pop = draw_population(load_personas(), 3000, seed=2)
    vertical, lat = expected_histograms(pop, 1000, 3000)
    # seconds at their bin-centre speeds give back the yearly distance exactly
    dist_m = (vertical * np.asarray(SPEED_BINS_MPS)).sum(axis=(1, 2))
    np.testing.assert_allclose(dist_m, pop.distance_km[1000:] * 1000, rtol=1e-12)
    # curve seconds are the customer's share of its riding time, all in valid cells
    t_s = vertical.sum(axis=(1, 2))
    np.testing.assert_allclose(lat.sum(axis=(1, 2)), pop.curve_share[1000:] * t_s, rtol=1e-12)
    assert lat[:, ~lateral_valid_cells()].max() == 0.0
    # class shares of the distance are the drawn ones
    share = (vertical * np.asarray(SPEED_BINS_MPS)).sum(axis=2) / dist_m[:, None]
    np.testing.assert_allclose(share, pop.class_share[1000:], atol=1e-12)


def test_seeded_population_is_reproducible() -> None:
    ps = load_personas()
    a, b, c = (draw_population(ps, 5000, seed=s) for s in (7, 7, 8))
    for name in ("persona_index", "distance_km", "class_share", "pace", "curve_share"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(a.distance_km, c.distance_km)
    docs = []
    for pop in (a, b):
        scores = score_population(pop, [table_4_6()])
        docs.append(report_json(build_report(pop, scores, [(table_4_6(), "t")], [50, 95])))
    assert docs[0] == docs[1]
    # the personas' realised shares follow the configured ones (multinomial, 3 sd)
    counts = a.persona_counts()
    for p, n in zip(ps.personas, counts, strict=True):
        assert abs(n - 5000 * p.share) < 3 * math.sqrt(5000 * p.share * (1 - p.share))


def test_null_cells_are_uncovered_not_zero_damage() -> None:
    # 10 % of the distance on class H, whose Table 4.6 row is all null
    doc = solo(classes={"share": {"A": 0.9, "H": 0.1}},
               speed={"A": {"mean_mps": 20, "sd_mps": 0}, "H": {"mean_mps": 5, "sd_mps": 0}})
    pop = draw_population(parse_personas(doc, "t"), 10, seed=0)
    s = score_population(pop, [table_4_6()])
    # H: 1,000 km at 5 m/s = 200,000 s uncovered; A: 9,000 km at 20 m/s x 0.25
    np.testing.assert_allclose(s.uncovered_s[:, 0], 200_000.0, rtol=1e-12)
    np.testing.assert_allclose(s.damage_score[:, 0], 9e6 / 20 * 0.25, rtol=1e-12)
    r = build_report(pop, s, [(table_4_6(), "t")], [95.0], replicates=0).loads[0]
    assert r.customers_with_uncovered == 10
    assert r.uncovered_share == pytest.approx(200_000 / (200_000 + 450_000), rel=1e-12)


def test_persona_shares_among_the_top() -> None:
    doc = solo()
    doc["persona"]["solo"]["share"] = 0.9
    heavy = copy.deepcopy(doc["persona"]["solo"])
    heavy["share"] = 0.1
    heavy["distance"] = {"median_km": 40000, "sigma": 0}  # four times the damage
    doc["persona"]["heavy"] = heavy
    pop = draw_population(parse_personas(doc, "t"), 2000, seed=1)
    s = score_population(pop, [table_4_6()])
    n_heavy = int(pop.persona_counts()[1])
    k, shares = top_persona_shares(s.damage_score[:, 0], pop.persona_index, 2, 5.0)
    assert k == 100 and n_heavy > 100 and shares.tolist() == [0.0, 1.0]
    # the top 50 % hold every heavy customer and solo ones for the rest
    k, shares = top_persona_shares(s.damage_score[:, 0], pop.persona_index, 2, 50.0)
    assert shares[1] == pytest.approx(n_heavy / k, rel=1e-12)


# ---------------------------------------------------------------- bootstrap


def test_order_statistic_draws_have_the_resampling_distribution() -> None:
    # The r-th smallest of a resample is x_(M) with P(M <= m) = P(Bin(n, m/n) >= r).
    # Both samplers are compared with that CDF by the Kolmogorov distance; 1.95/sqrt(B)
    # is its 0.1 % critical value, so a wrong identity (or sampler) fails.
    n, r, b = 40, nearest_rank(90, 40), 20_000
    rng = np.random.default_rng(0)
    exact = binom.sf(r - 1, n, np.arange(1, n + 1) / n)
    for draws in (bootstrap_ordinals(n, r, b, rng),
                  resample_ordinals(np.arange(n, dtype=float), r, b, rng, block=500)):
        ecdf = np.searchsorted(np.sort(draws), np.arange(1, n + 1), side="right") / b
        assert np.abs(ecdf - exact).max() < 1.95 / math.sqrt(b)
        assert draws.min() >= 1 and draws.max() <= n


def test_order_statistic_window_drops_nothing() -> None:
    # only m within 40 sd + 64 of r are computed; inverting the full CDF over m = 1..n
    # with the same uniforms gives the same ordinals, at the extremes too
    for n in (10, 1000, 100_000):
        for p in (0.001, 1.0, 50.0, 95.0, 99.9, 100.0):
            r = nearest_rank(p, n)
            draws = bootstrap_ordinals(n, r, 5000, np.random.default_rng(n))
            full = binom.sf(r - 1, n, np.arange(1, n + 1) / n)
            full[-1] = 1.0
            u = np.random.default_rng(n).random(5000)
            np.testing.assert_array_equal(draws, np.searchsorted(full, u, side="left") + 1)


def test_bootstrap_interval_has_nominal_coverage() -> None:
    # 1,000 samples of N = 2,000 from the standard exponential, P95 = ln 20. The
    # percentile bootstrap's exact coverage there is 0.947 (binomial computation),
    # -> 0.95 as N grows. Covered counts ~ Binomial(1000, 0.95): sd 6.9; allow 3 sd.
    rng = np.random.default_rng(2026)
    true = math.log(20.0)
    covered = 0
    for _ in range(1000):
        x = rng.exponential(size=2000)
        q = quantile_interval(x, 95.0, replicates=1000, confidence=0.95, rng=rng)
        assert q.ci_low is not None and q.ci_high is not None
        covered += q.ci_low <= true <= q.ci_high
    assert abs(covered - 950) <= 3 * math.sqrt(1000 * 0.95 * 0.05)


def test_population_bootstrap_covers_the_true_quantile() -> None:
    # Through the whole pipeline: 300 populations of 2,000 customers whose score is
    # lognormal (distance scatter only), true P95 = 0.25 / 20 median exp(0.5 z_0.95).
    # Covered ~ Binomial(300, 0.95): sd 3.8; allow 3 sd around 285.
    doc = solo(distance={"median_km": 8000, "sigma": 0.5}, classes={"share": {"A": 1.0}},
               curves={"time_share": 0.0, "median_curvature_1pm": 0.01, "sigma": 0})
    ps = parse_personas(doc, "t")
    true = 0.25 / 20.0 * 8e6 * math.exp(0.5 * Z_95)
    covered = 0
    for seed in range(300):
        pop = draw_population(ps, 2000, seed)
        scores = score_population(pop, [table_4_6()])
        p = build_report(pop, scores, [(table_4_6(), "t")], [95.0],
                         replicates=1000).loads[0].percentiles[0]
        assert p.ci_low is not None and p.ci_high is not None
        covered += p.ci_low <= true <= p.ci_high
    assert abs(covered - 285) <= 3 * math.sqrt(300 * 0.95 * 0.05)


# ---------------------------------------------------------------- persona files


def test_shipped_personas_match_the_demo_names_and_shares() -> None:
    ps = load_personas()
    demo = tomllib.loads((REPO / "motoprofile/data/personas.toml").read_text())["persona"]
    assert ps.names == tuple(demo) == ("commuter", "tourer", "sporty", "offroad")
    assert [p.share for p in ps.personas] == [demo[n]["share"] for n in ps.names]
    assert all(p.distance_sigma > 0 and p.class_concentration for p in ps.personas)


def _error(tmp_path: Path, text: str) -> str:
    f = tmp_path / "p.toml"
    f.write_text(text)
    with pytest.raises(FleetConfigError) as e:
        load_personas(f)
    msg = str(e.value)
    assert str(f) in msg
    return msg


GOOD = """
[persona.a]
share = 1.0
distance = { median_km = 5000, sigma = 0 }
classes = { share = { A = 1.0 } }
speed = { A = { mean_mps = 20, sd_mps = 0 } }
"""


def test_persona_file_errors_name_the_file_and_key(tmp_path: Path) -> None:
    f = tmp_path / "ok.toml"
    f.write_text(GOOD)
    p = load_personas(f).personas[0]
    assert p.class_concentration is None and p.curve_time_share == 0 and p.lateral_g == 1.0
    assert "persona.a.distance.sigmaa: unknown key" in _error(
        tmp_path, GOOD.replace("sigma = 0", "sigmaa = 0"))
    assert "persona.a.distance.sigma: must be a number >= 0" in _error(
        tmp_path, GOOD.replace("sigma = 0", "sigma = -1"))
    assert "persona.*.share: the persona shares add up to 0.5" in _error(
        tmp_path, GOOD.replace("share = 1.0", "share = 0.5"))
    assert "persona.a.classes.share: the class shares add up to 0.5" in _error(
        tmp_path, GOOD.replace("A = 1.0", "A = 0.5"))
    assert "no speed for class(es) B" in _error(
        tmp_path, GOOD.replace("A = 1.0", "A = 0.5, B = 0.5"))
    assert "persona.a.classes.share.X: unknown key" in _error(
        tmp_path, GOOD.replace("A = 1.0", "X = 1.0"))
    assert "mean_mps: must be a number >= 2.5" in _error(
        tmp_path, GOOD.replace("mean_mps = 20", "mean_mps = 1"))
    assert "persona.a.rider.lateral_g" in _error(
        tmp_path, GOOD + "rider = { lateral_g = 2.0 }\n")
    assert "persona.a.legs: unknown key" in _error(tmp_path, GOOD + "legs = []\n")
    assert "schema" in _error(tmp_path, 'schema = "motoprofile.population-personas/9"\n' + GOOD)
    assert "not valid TOML" in _error(tmp_path, "[persona.a\n")
    assert "no [persona.NAME] tables" in _error(tmp_path, "")
    assert "median_km: missing" in _error(tmp_path, GOOD.replace("median_km = 5000, ", ""))
    # the demo's leg-based file is a different description, told apart clearly
    with pytest.raises(FleetConfigError, match="unknown key"):
        load_personas(REPO / "motoprofile/data/personas.toml")
    with pytest.raises(FleetConfigError, match="no such personas file"):
        load_personas(tmp_path / "missing.toml")
    with pytest.raises(FleetConfigError, match="a folder, not a personas file"):
        load_personas(tmp_path)
    # inf concentration is "no scatter", as absent
    inf = load_personas_text(tmp_path, GOOD.replace("A = 1.0 }", "A = 1.0 }, concentration = inf"))
    assert inf.personas[0].class_concentration is None


def load_personas_text(tmp_path: Path, text: str) -> Any:
    f = tmp_path / "x.toml"
    f.write_text(text)
    return load_personas(f)

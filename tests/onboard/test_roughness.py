"""Tests of the onboard roughness classifier (thesis Appendix B).

Accuracy goals are those of the foundation issue; rides come from
:mod:`onboard.simulation` (ISO 8608 roads with the one-sided amplitude, the
half-vehicle's time-domain response, sampled at 100/200 Hz with 0.1 mm
quantisation and noise).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from onboard.dampers import DamperCurve
from onboard.errors import ConfigError, SignalError
from onboard.iso8608 import band_weights, classify_bands, gd_n0_m3, octave_band_matrix_m3
from onboard.roughness import (
    REASONS,
    RoughnessClassifier,
    RoughnessConfig,
    SecondResults,
    _band_sums,
    class_margin_dec,
    classify_roughness,
)
from onboard.simulation.mismatch import mismatched_vehicles
from onboard.simulation.ride import random_speed_profile, simulate_ride, speed_ramps
from onboard.simulation.road import piecewise_road, stationary_road
from onboard.vehicle import default_vehicle

VEHICLE = default_vehicle()
SPEEDS_MPS = (5.0, 10.0, 20.0, 30.0, 45.0, 60.0)


def _ride(cls: str, speed: float, duration_s: float, fs_hz: float, seed: int, sim=VEHICLE):
    road = stationary_road(cls, speed * duration_s + 10.0, seed=seed)
    return simulate_ride(sim, road, np.full(int(duration_s * 1000), speed), fs_hz=fs_hz,
                         seed=seed)


def _interior(r: SecondResults, window_s: float = 4.0) -> np.ndarray:
    """Seconds whose whole window lies inside the ride (after the first window)."""
    k = np.arange(len(r))
    half = int(np.ceil(window_s / 2))
    return (k >= half) & (k < len(r) - half)


def _score(r: SecondResults, truth: np.ndarray, sel: np.ndarray) -> tuple[int, int]:
    # A null second counts as wrong: the goal is correct classes, not few answers.
    return int(np.sum(r.class_index[sel] == truth[: len(r)][sel])), int(sel.sum())


@pytest.mark.parametrize("fs_hz", [200.0, 100.0])
def test_stationary_roads_same_model(fs_hz: float) -> None:
    # Issue goal: classes A-E at 5-60 m/s, simulation model = classifier model:
    # at least 98 % of seconds correct after the first window.
    good = total = 0
    for i, cls in enumerate("ABCDE"):
        for j, v in enumerate(SPEEDS_MPS):
            ride = _ride(cls, v, 24.0, fs_hz, seed=10 * i + j)
            r = classify_roughness(VEHICLE, fs_hz, ride.speed_mps, ride.susp_front_m,
                                   ride.susp_rear_m)
            g, t = _score(r, ride.true_class, _interior(r))
            good, total = good + g, total + t
    assert total == 5 * 6 * 20
    assert good / total >= 0.98, f"{good}/{total}"


@pytest.mark.parametrize("mismatch", ["stiffness+20", "stiffness-20", "damping+20",
                                      "damping-20", "tyre-25", "pillion+80kg"])
def test_model_mismatch(mismatch: str) -> None:
    # Issue goal: simulation model with stiffness/damping +-20 %, tyre
    # stiffness -25 % or +80 kg pillion, classified with the default vehicle:
    # at least 93 % correct.
    sim = mismatched_vehicles(VEHICLE)[mismatch]
    good = total = 0
    for i, cls in enumerate("ABCDE"):
        for j, v in enumerate(SPEEDS_MPS):
            ride = _ride(cls, v, 16.0, 200.0, seed=100 + 10 * i + j, sim=sim)
            r = classify_roughness(VEHICLE, 200.0, ride.speed_mps, ride.susp_front_m,
                                   ride.susp_rear_m)
            g, t = _score(r, ride.true_class, _interior(r))
            good, total = good + g, total + t
    assert good / total >= 0.93, f"{good}/{total}"


@pytest.mark.parametrize("fs_hz", [200.0, 100.0])
def test_piecewise_roads_with_acceleration(fs_hz: float) -> None:
    # Issue goal: 50-500 m segments of different classes, accelerating and
    # braking: at least 90 % correct outside 2 s around each class change.
    good = total = 0
    for seed in range(3):
        rng = np.random.default_rng(seed)
        speed = random_speed_profile(rng, 240.0)
        need = float(np.sum(speed)) / 1000.0 + 50.0
        segments, s = [], 0.0
        while s < need:
            length = float(rng.uniform(50, 500))
            segments.append((length, "ABCDE"[int(rng.integers(5))]))
            s += length
        road = piecewise_road(segments, seed=seed)
        ride = simulate_ride(VEHICLE, road, speed, fs_hz=fs_hz, seed=seed)
        r = classify_roughness(VEHICLE, fs_hz, ride.speed_mps, ride.susp_front_m,
                               ride.susp_rear_m)
        ends = np.cumsum([seg[0] for seg in segments])[:-1]
        t_change = np.interp(ends, ride.distance_m + VEHICLE.wheelbase_m, ride.t_s,
                             right=np.inf)
        k = np.arange(len(r))
        # A second [k, k+1) is outside 2 s of every change.
        far = np.all((k[:, None] + 1 < t_change[None, :] - 2.0)
                     | (k[:, None] > t_change[None, :] + 2.0), axis=1)
        sel = far & _interior(r) & (ride.true_class[: len(r)] >= 0)
        g, t = _score(r, ride.true_class, sel)
        good, total = good + g, total + t
    assert total > 300
    assert good / total >= 0.90, f"{good}/{total}"


def test_gd_estimate_close_to_class_centre() -> None:
    # Same model, stationary class C at 20 m/s: the per-second G_d(n0)
    # estimate scatters around the class centre 256e-6 m^3 (thesis Table 4.3);
    # the median lies well inside the class (a factor 2 either side).
    ride = _ride("C", 20.0, 30.0, 200.0, seed=3)
    r = classify_roughness(VEHICLE, 200.0, ride.speed_mps, ride.susp_front_m, ride.susp_rear_m)
    ratio = np.nanmedian(r.gd_n0_m3) / gd_n0_m3("C")
    assert 0.8 < ratio < 1.25


def test_band_sums_equal_dense_gaussian_weights() -> None:
    # The two-bands-per-line accumulation equals the dense weights of iso8608.
    rng = np.random.default_rng(1)
    f = np.arange(2, 300) * 0.25
    for v in (3.0, 7.7, 20.0, 61.0):
        n = f / v
        g = rng.uniform(0.5, 2.0, f.size)
        w = band_weights(n)
        dense = (w @ g) / 1.0
        lines = np.count_nonzero(w, axis=1)
        sm, _, _, ln = _band_sums(np.log2(n)[None, :], g[None, :], g[None, :], g[None, :])
        np.testing.assert_array_equal(ln[0], lines)
        has = lines > 0
        np.testing.assert_allclose(sm[0][has], dense[has], rtol=1e-12)


def _short_ride(fs_hz: float = 200.0):
    road = stationary_road("D", 200.0, seed=5)
    speed = speed_ramps([(0.0, 0.0), (1.0, 0.0), (3.0, 12.0), (10.0, 15.0)], 1000.0)
    return simulate_ride(VEHICLE, road, speed, fs_hz=fs_hz, seed=5)


def _same(a: SecondResults, b: SecondResults) -> None:
    np.testing.assert_array_equal(a.second, b.second)
    np.testing.assert_array_equal(a.class_index, b.class_index)
    assert a.reason == b.reason
    np.testing.assert_array_equal(a.bands_used, b.bands_used)
    np.testing.assert_allclose(a.speed_mps, b.speed_mps, rtol=0, atol=0)
    np.testing.assert_allclose(a.gd_n0_m3, b.gd_n0_m3, rtol=1e-12)


def test_chunk_invariance_every_split_point() -> None:
    ride = _short_ride(100.0)
    cols = (ride.speed_mps, ride.susp_front_m, ride.susp_rear_m)
    whole = classify_roughness(VEHICLE, 100.0, *cols)
    assert len(whole) == 10 and sum(c >= 0 for c in whole.class_index) >= 3
    for n in range(ride.speed_mps.size + 1):
        clf = RoughnessClassifier(VEHICLE, 100.0)
        parts = [clf.push(*(c[:n] for c in cols)), clf.push(*(c[n:] for c in cols)),
                 clf.finish()]
        _same(SecondResults.concat(parts), whole)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.integers(min_value=0, max_value=2000), min_size=1, max_size=12))
def test_chunk_invariance_many_chunks(cuts: list[int]) -> None:
    ride = _short_ride(200.0)
    cols = (ride.speed_mps, ride.susp_front_m, ride.susp_rear_m)
    whole = classify_roughness(VEHICLE, 200.0, *cols)
    edges = [0, *sorted(cuts), ride.speed_mps.size]
    clf = RoughnessClassifier(VEHICLE, 200.0)
    parts = [clf.push(*(c[a:b] for c in cols)) for a, b in itertools.pairwise(edges)]
    _same(SecondResults.concat([*parts, clf.finish()]), whole)


def test_reasons_for_null_seconds() -> None:
    ride = _short_ride(200.0)
    r = classify_roughness(VEHICLE, 200.0, ride.speed_mps, ride.susp_front_m, ride.susp_rear_m)
    # 0-1 s: the bike starts from standstill (mean speed below 2.5 m/s).
    assert r.reason[0] == "standstill" and r.class_index[0] == -1
    # Second 1 is moving but its window reaches before the start of the data.
    assert r.reason[1] == "edge"
    # The last seconds' windows reach past the end.
    assert r.reason[-1] == "edge" and r.reason[-2] == "edge"
    assert all(x is None or x in REASONS for x in r.reason)
    assert all((x is None) == (c >= 0) for x, c in zip(r.reason, r.class_index, strict=True))


def test_gap_and_nan_give_null_not_guess() -> None:
    ride = _ride("C", 20.0, 20.0, 200.0, seed=2)
    sf = ride.susp_front_m.copy()
    sf[2000:2010] = np.nan  # 10 samples missing at t = 10 s
    r = classify_roughness(VEHICLE, 200.0, ride.speed_mps, sf, ride.susp_rear_m)
    # Every second whose 4 s window covers t = 10.0-10.05 s is a gap.
    for k in range(8, 12):
        assert r.reason[k] == "gap", k
    assert r.reason[6] is None and r.reason[13] is None
    speed = ride.speed_mps.copy()
    speed[1000:1200] = np.nan  # a whole second without speed
    r = classify_roughness(VEHICLE, 200.0, speed, ride.susp_front_m, ride.susp_rear_m)
    assert r.reason[5] == "gap" and np.isnan(r.speed_mps[5]) and r.distance_m[5] == 0.0


def test_strong_acceleration_is_rejected() -> None:
    # From 3 m/s to 40 m/s in 4 s (9 m/s^2): the window's speed spans more than its mean.
    road = stationary_road("C", 400.0, seed=1)
    speed = speed_ramps([(0.0, 3.0), (4.0, 3.0), (8.0, 40.0), (14.0, 40.0)], 1000.0)
    ride = simulate_ride(VEHICLE, road, speed, fs_hz=200.0, seed=1)
    r = classify_roughness(VEHICLE, 200.0, ride.speed_mps, ride.susp_front_m, ride.susp_rear_m)
    assert "acceleration" in r.reason[3:8]


def test_too_few_bands() -> None:
    # A perfectly flat road gives travel below the sensor noise floor in every band.
    n = 200 * 12
    r = classify_roughness(VEHICLE, 200.0, np.full(n, 20.0), np.zeros(n), np.zeros(n))
    assert set(r.reason[2:-2]) == {"too_few_bands"}


def test_bad_arguments() -> None:
    with pytest.raises(ConfigError, match="whole number"):
        RoughnessClassifier(VEHICLE, 200.5)
    with pytest.raises(ConfigError, match="window_s"):
        RoughnessConfig(window_s=0.5)
    clf = RoughnessClassifier(VEHICLE, 100.0)
    with pytest.raises(SignalError, match="differ in length"):
        clf.push(np.zeros(3), np.zeros(4), np.zeros(3))
    clf.finish()
    with pytest.raises(ConfigError, match="after finish"):
        clf.push(np.zeros(3), np.zeros(3), np.zeros(3))


def test_empty_and_short_input() -> None:
    r = classify_roughness(VEHICLE, 100.0, np.zeros(0), np.zeros(0), np.zeros(0))
    assert len(r) == 0
    r = classify_roughness(VEHICLE, 100.0, np.full(150, 10.0), np.zeros(150), np.zeros(150))
    assert len(r) == 1 and r.reason == ("edge",)


def test_same_road_same_gd_from_profile_and_from_travel() -> None:
    # Convention check by equivalence (STYLE.md): the spatial PSD of the
    # profile in m^3 equals v times the temporal road PSD the classifier
    # rebuilds from travel. Both classifiers estimate G_d(n0) of one road.
    from onboard.profile import classify_profile

    road = stationary_road("D", 25.0 * 60 + 20.0, seed=11)
    from_profile = classify_profile(road.z_m, road.ds_m)
    ride = simulate_ride(VEHICLE, road, np.full(60_000, 25.0), fs_hz=200.0, seed=11)
    r = classify_roughness(VEHICLE, 200.0, ride.speed_mps, ride.susp_front_m, ride.susp_rear_m)
    from_travel = float(np.exp(np.nanmean(np.log(r.gd_n0_m3))))
    assert from_profile.road_class == "D"
    # Both within 15 % of each other: the bands differ (the profile sees
    # long wavelengths the 4 s window cannot), so they agree only as
    # estimates of the same ISO line.
    assert from_travel == pytest.approx(from_profile.gd_n0_m3, rel=0.15)


# --- damper tables ---------------------------------------------------------------------

DIGRESSIVE_FRONT = DamperCurve((-1.5, -0.1, 0.0, 0.1, 1.5), (-1990.0, -240.0, 0.0, 100.0, 590.0))
DIGRESSIVE_REAR = DamperCurve((-1.5, -0.1, 0.0, 0.1, 1.5), (-2450.0, -300.0, 0.0, 125.0, 740.0))


def _mixed_ride(fs_hz: float = 100.0):
    road = piecewise_road([(150.0, "B"), (150.0, "D"), (150.0, "C")], seed=4)
    return simulate_ride(VEHICLE, road, np.full(int(440.0 / 15.0 * 1000), 15.0), fs_hz=fs_hz,
                         seed=4)


def test_without_tables_the_linear_coefficients_are_used() -> None:
    ride = _mixed_ride()
    r = classify_roughness(VEHICLE, 100.0, ride.speed_mps, ride.susp_front_m, ride.susp_rear_m)
    ok = r.class_index >= 0
    np.testing.assert_array_equal(r.damping_nspm[ok], [[800.0, 1000.0]] * int(ok.sum()))


def test_linear_tables_classify_like_the_linear_coefficients() -> None:
    # Tables that are the vehicle's own linear dampers: the per-window path
    # (equivalent damping, Woodbury update) must give the same answer.
    ride = _mixed_ride()
    cols = (ride.speed_mps, ride.susp_front_m, ride.susp_rear_m)
    tables = VEHICLE.replace(damper_front=DamperCurve.linear(800.0),
                             damper_rear=DamperCurve.linear(1000.0))
    plain = classify_roughness(VEHICLE, 100.0, *cols)
    with_tables = classify_roughness(tables, 100.0, *cols)
    assert set(plain.class_index[plain.class_index >= 0]) == {1, 2, 3}
    np.testing.assert_array_equal(with_tables.class_index, plain.class_index)
    np.testing.assert_allclose(with_tables.gd_n0_m3, plain.gd_n0_m3, rtol=1e-8)
    np.testing.assert_allclose(with_tables.damping_nspm, plain.damping_nspm, rtol=1e-12)


def test_table_damping_follows_the_travel_velocity() -> None:
    # A digressive damper linearised per window: less damping on the rough
    # stretch (fast travel) than on the smooth one, and the value equals the
    # table's equivalent damping at the rms wheel-travel velocity of the
    # simulated response (here sampled at 1 kHz, without noise: the truth).
    ride = _mixed_ride()
    truth = simulate_ride(VEHICLE, ride.road, np.full(int(440.0 / 15.0 * 1000), 15.0),
                          fs_hz=1000.0, seed=4, quantisation_m=0.0, noise_m=0.0)
    vehicle = VEHICLE.replace(damper_front=DIGRESSIVE_FRONT, damper_rear=DIGRESSIVE_REAR)
    r = classify_roughness(vehicle, 100.0, ride.speed_mps, ride.susp_front_m, ride.susp_rear_m)
    vel = np.gradient(truth.susp_front_m, 1e-3)
    for k in (5, 15, 25):  # inside B, D and C
        # Second k's window: [k - 1.5 s, k + 2.5 s), Hann-weighted.
        window = vel[k * 1000 - 1500: k * 1000 + 2500]
        taper = np.hanning(window.size)
        rms = np.sqrt(np.sum(taper**2 * (window - window.mean()) ** 2) / np.sum(taper**2))
        want = DIGRESSIVE_FRONT.equivalent_damping_nspm(rms)
        np.testing.assert_allclose(r.damping_nspm[k, 0], want, rtol=0.01)
    assert r.damping_nspm[15, 0] < r.damping_nspm[25, 0] < r.damping_nspm[5, 0]


def test_tables_stream_like_the_whole_signal() -> None:
    ride = _mixed_ride()
    vehicle = VEHICLE.replace(damper_front=DIGRESSIVE_FRONT, damper_rear=DIGRESSIVE_REAR)
    cols = (ride.speed_mps, ride.susp_front_m, ride.susp_rear_m)
    whole = classify_roughness(vehicle, 100.0, *cols)
    for cuts in ([137], [50, 51, 999, 2500]):
        clf = RoughnessClassifier(vehicle, 100.0)
        edges = [0, *cuts, ride.speed_mps.size]
        parts = [clf.push(*(c[a:b] for c in cols)) for a, b in itertools.pairwise(edges)]
        got = SecondResults.concat([*parts, clf.finish()])
        _same(got, whole)
        np.testing.assert_allclose(got.damping_nspm, whole.damping_nspm, rtol=1e-12)


# --- certainty: G_d(n0) estimate and margin to the nearer class boundary ----------------

_A_LINE = np.log10(octave_band_matrix_m3()[:, 0])
_STEP = np.log10(4.0)


@settings(max_examples=300, deadline=None)
@given(offsets=st.lists(st.floats(-1.5, 1.5), min_size=10, max_size=10),
       centre=st.integers(0, 7),
       mask=st.lists(st.booleans(), min_size=10, max_size=10).filter(any))
def test_margin_is_the_shift_that_changes_the_class(offsets, centre, mask) -> None:
    # By definition (thesis Eq. 3.15 decides): moving every band value by the
    # margin (plus a hair) in one direction changes the class; by a hair less,
    # in either direction, it does not.
    x = centre * _STEP + np.array(offsets)
    sm = 10.0 ** (x + _A_LINE)
    m = np.array(mask)
    cls = classify_bands(sm, m).class_index
    margin = class_margin_dec(sm[None], m[None], np.array([cls]))[0]
    assert np.isfinite(margin) and margin >= 0.0
    eps = 1e-7

    def at(shift: float) -> int:
        return int(classify_bands(sm * 10.0 ** shift, m).class_index)

    inside = max(margin - eps, 0.0)  # a second on a boundary has margin 0
    assert at(inside) == cls and at(-inside) == cls
    assert at(margin + eps) != cls or at(-(margin + eps)) != cls


@pytest.mark.parametrize(("position", "want"), [(0.0, 0.301), (0.1, 0.201), (-0.25, 0.051),
                                                (0.29, 0.011)])
def test_margin_of_agreeing_bands_is_the_distance_to_the_class_limit(position, want) -> None:
    # ISO 8608 class limits lie a factor 2 either side of the centre
    # (log10 2 = 0.301 decade): bands that agree have exactly that margin.
    sm = 10.0 ** (2 * _STEP + position + _A_LINE)
    m = np.ones(10, bool)
    r = classify_bands(sm, m)
    assert int(r.class_index) == 2
    margin = class_margin_dec(sm[None], m[None], np.array([r.class_index]))[0]
    assert margin == pytest.approx(want, abs=1.5e-3)
    assert np.log10(float(r.gd_n0_m3) / gd_n0_m3("C")) == pytest.approx(position, abs=1e-12)


def test_class_a_and_h_have_one_neighbour() -> None:
    # 0.2 decade below A's centre, 0.25 above H's: the only boundary is on the
    # other side of the centre (the ISO table has no class beyond A or H).
    m = np.ones((2, 10), bool)
    sm = np.vstack([10.0 ** (-0.2 + _A_LINE), 10.0 ** (7 * _STEP + 0.25 + _A_LINE)])
    margin = class_margin_dec(sm, m, np.array([0, 7]))
    np.testing.assert_allclose(margin, [np.log10(2) + 0.2, np.log10(2) + 0.25], atol=1e-9)
    assert np.isnan(class_margin_dec(sm, m, np.array([-1, -1]))).all()


def test_classified_seconds_carry_their_margin() -> None:
    ride = _ride("C", 20.0, 30.0, 200.0, seed=3)
    r = classify_roughness(VEHICLE, 200.0, ride.speed_mps, ride.susp_front_m, ride.susp_rear_m)
    ok = r.class_index >= 0
    assert ok.sum() > 20
    assert np.all(np.isfinite(r.margin_dec[ok])) and np.all(r.margin_dec[ok] >= 0)
    assert np.isnan(r.margin_dec[~ok]).all()
    # Stationary class C at its centre: most seconds sit well inside the class.
    assert np.median(r.margin_dec[ok]) > 0.15

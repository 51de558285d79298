"""onboard.rider_profile on arrays with known answers: the 1-s kernel, the fit, the quantiles."""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable
from datetime import UTC, datetime

import numpy as np
import pytest

from onboard.classified_log import (
    ClassifiedLog,
    SecondRecord,
    VehicleModelRef,
    histograms_from_records,
    make_log_id,
)
from onboard.curves import G_MPS2
from onboard.errors import ConfigError, InputError
from onboard.rider_profile import (
    MIN_PHASE_S,
    GGPoints,
    ProfileSettings,
    derive_profile,
    fit_constant_accel,
    gg_points,
    lateral_accel_mps2,
    phase_weights,
    rider_profile_from_logs,
    rider_toml,
)

_FS = 10_000  # fine time grid for exact 1-s means of a known acceleration


def means_mps(accel: Callable[[np.ndarray], np.ndarray], seconds: int = 12,
              v0_mps: float = 25.0) -> np.ndarray:
    """1-s mean speeds of ``v0 + integral accel`` (exact for steps of accel on the grid)."""
    t = (np.arange(seconds * _FS) + 0.5) / _FS
    a = accel(t)
    v = v0_mps + (np.cumsum(a) - 0.5 * a) / _FS  # speed at the middle of each grid step
    return v.reshape(seconds, _FS).mean(axis=1)


def box(a_mps2: float, start_s: float, length_s: float) -> Callable[[np.ndarray], np.ndarray]:
    return lambda t: np.where((t >= start_s) & (t < start_s + length_s), a_mps2, 0.0)


def fit_run(v: np.ndarray, tolerance: float = 0.01):
    d = np.diff(v)
    tau = np.arange(1, v.size, dtype=float)
    nz = np.flatnonzero(np.abs(d) > 1e-6)
    a, b = int(nz[0]), int(nz[-1])
    lo, hi = max(a - 1, 0), min(b + 1, d.size - 1)
    return fit_constant_accel(tau[lo:hi + 1], d[lo:hi + 1], tau[a], tau[b], tolerance), d


# -- the kernel ---------------------------------------------------------------------------


def test_lateral_acceleration_is_v_squared_c() -> None:
    # 20 m/s on a 100 m radius: 4 m/s^2 (a_lat = v^2 / R)
    assert lateral_accel_mps2(np.array([20.0]), np.array([-0.01]))[0] == pytest.approx(4.0)


@pytest.mark.parametrize(("start_s", "length_s"), [(4.0, 1.0), (4.3, 0.8), (4.55, 1.3),
                                                   (4.9, 2.2), (4.25, 4.0)])
def test_differences_of_means_are_the_triangle_average(start_s: float, length_s: float) -> None:
    # The module's claim: v_(k+1) - v_k = A * phase_weights, whose sum is the duration.
    v = means_mps(box(-7.0, start_s, length_s))
    w = phase_weights(np.arange(1, v.size, dtype=float), start_s, length_s + start_s)
    np.testing.assert_allclose(np.diff(v), -7.0 * w, atol=1e-9)
    assert w.sum() == pytest.approx(length_s)


@pytest.mark.parametrize(("length_s", "low", "high"), [(1.0, 0.50, 0.75), (1.5, 0.719, 0.938)])
def test_short_phases_read_low_from_one_second_means(length_s: float, low: float,
                                                     high: float) -> None:
    # Docstring: a 1-s phase reads 50-75 % of A, a 1.5-s one 72-94 %, by alignment.
    readings = [np.diff(means_mps(box(5.0, 4.0 + off, length_s))).max() / 5.0
                for off in np.linspace(0.0, 0.95, 20)]
    assert min(readings) == pytest.approx(low, abs=0.01)
    assert max(readings) == pytest.approx(high, abs=0.01)


@pytest.mark.parametrize(("start_s", "length_s"), [(4.3, 0.8), (4.0, 1.3), (4.55, 1.3),
                                                   (4.9, 2.2), (4.25, 4.0)])
def test_fit_recovers_a_constant_acceleration(start_s: float, length_s: float) -> None:
    fit, d = fit_run(means_mps(box(-7.0, start_s, length_s)))
    assert fit is not None
    assert fit.accel_mps2 == pytest.approx(-7.0, rel=1e-3)
    assert fit.start_s == pytest.approx(start_s, abs=2e-3)
    assert fit.end_s == pytest.approx(start_s + length_s, abs=2e-3)
    if length_s < 2.0:
        assert abs(d).max() < 0.95 * 7.0  # the plain difference alone would miss it


def test_fit_reads_a_phase_shorter_than_the_minimum_low() -> None:
    fit, _ = fit_run(means_mps(box(-7.0, 4.4, 0.3)))
    assert fit is not None and fit.end_s - fit.start_s >= MIN_PHASE_S - 1e-9
    # the same speed change over 0.5 s or more: at most 0.3 / 0.5 of the acceleration
    assert -7.0 * 0.3 / MIN_PHASE_S - 0.05 <= fit.accel_mps2 < 0.0


@pytest.mark.parametrize("shape", ["sine", "triangle"])
def test_fit_of_a_smooth_pulse_stays_below_its_peak(shape: str) -> None:
    def pulse(t: np.ndarray) -> np.ndarray:
        if shape == "sine":  # half sine over 3 s, peak 7
            return np.where((t >= 4) & (t < 7), -7.0 * np.sin(np.pi * (t - 4) / 3), 0.0)
        return np.where((t >= 4) & (t < 6), -7.0 * (1 - np.abs(t - 5)), 0.0)

    fit, d = fit_run(means_mps(pulse), tolerance=0.05)
    assert fit is not None
    assert abs(d).max() < abs(fit.accel_mps2) < 7.0


def test_fit_refuses_what_one_phase_cannot_explain() -> None:
    two = lambda t: box(-7.0, 4.0, 1.0)(t) + box(-7.0, 6.5, 1.0)(t)  # noqa: E731
    assert fit_run(means_mps(two))[0] is None


# -- gg points ----------------------------------------------------------------------------


def ride_records() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """30 m/s, a 1.3-s braking at 8 m/s^2, 19.6 m/s, then 6 s in an 80 m curve (4.8 m/s^2)."""
    v = means_mps(box(-8.0, 5.2, 1.3), seconds=20, v0_mps=30.0)
    c = np.full(v.size, np.nan)
    c[12:18] = 1.0 / 80.0
    return np.arange(v.size, dtype=float), v, c


def test_gg_points_fit_the_straight_braking_and_read_the_curve() -> None:
    t, v, c = ride_records()
    pts = gg_points(t, v, c)
    assert pts.t_s.size == 19
    assert pts.lon_mps2.min() == pytest.approx(-8.0, rel=1e-3)
    assert pts.fitted.sum() >= 1
    # inside the curve both seconds of a boundary have a_lat = v^2 c
    np.testing.assert_allclose(pts.lat_mps2[12:17], v[13:18] ** 2 / 80.0)
    assert pts.lat_mps2[11] == 0.0 and pts.lat_mps2[17] == 0.0  # smaller of the two seconds
    plain = gg_points(t, v, c, ProfileSettings(fit_tolerance=0.0))
    assert not plain.fitted.any() and plain.lon_mps2.min() > -0.9 * 8.0


def test_gg_points_skip_gaps_and_standstill_and_fit_no_run_across_them() -> None:
    t, v, c = ride_records()
    t = t.copy()
    t[6:] += 3.0  # three seconds missing in the middle of the braking
    v = v.copy()
    v[15] = 1.0  # standstill
    pts = gg_points(t, v, c)
    assert pts.t_s.size == 16
    assert 9.0 not in pts.t_s  # no boundary across the gap (records at 5 s and 9 s)
    assert 18.0 not in pts.t_s and 19.0 not in pts.t_s
    assert not pts.fitted.any()  # each half of the braking ends at a gap: no known neighbour


def test_gg_points_need_matching_arrays() -> None:
    with pytest.raises(InputError, match="1-D arrays"):
        gg_points(np.zeros(3), np.zeros(4), np.zeros(3))


# -- deriving the profile -----------------------------------------------------------------


def straight(classes: dict[str, tuple[int, float]]) -> tuple[np.ndarray, np.ndarray]:
    speed, klass = [], []
    for cls, (n, top) in classes.items():
        speed += list(np.linspace(0.5 * top, top, n))
        klass += ["ABCDEFGH".index(cls)] * n
    return np.array(speed), np.array(klass)


def points(lon_g: list[float], lat_g: list[float]) -> GGPoints:
    n = len(lon_g)
    return GGPoints(np.arange(n, dtype=float), np.array(lon_g) * G_MPS2,
                    np.array(lat_g) * G_MPS2, np.zeros(n, dtype=bool))


def test_derive_profile_quantiles_caps_and_speeds() -> None:
    lat = np.linspace(0.1, 0.6, 101) * G_MPS2  # quantile 0.99 = 0.595 g
    pts = points([0.3] * 50 + [-0.72] * 50 + [0.01] * 100, [0.0] * 200)
    speed, klass = straight({"A": (40, 30.0), "C": (30, 15.0), "D": (5, 8.0)})
    p = derive_profile(pts, lat, speed, klass, "r1", ProfileSettings(speed_quantile=1.0))
    assert p.lateral_g == pytest.approx(0.595)
    assert p.friction_g == pytest.approx(0.72)  # the braking points: radius 0.72 g
    assert p.accel_g == pytest.approx(0.3)  # well below the circle: a cap
    assert p.brake_g is None  # on the circle: no cap
    assert p.speed_mps == {"A": 30.0, "C": 15.0}  # D has 5 < 30 seconds
    assert p.class_seconds == {"A": 40, "C": 30, "D": 5}
    assert p.counts["accel_points"] == 50 and p.counts["brake_points"] == 50
    assert p.counts["combined_points"] == 100  # the 0.01 g points are below the floor
    assert any("D (5 s)" in w for w in p.warnings)


def test_friction_is_at_least_lateral_and_at_most_one() -> None:
    speed, klass = straight({"A": (40, 30.0)})
    p = derive_profile(points([0.1] * 10, [0.0] * 10), np.full(40, 0.5 * G_MPS2), speed, klass,
                       "r")
    assert p.friction_g == pytest.approx(0.5) and p.lateral_g == pytest.approx(0.5)
    big = derive_profile(points([1.2] * 10, [0.0] * 10), np.full(40, 1.1 * G_MPS2), speed,
                         klass, "r")
    assert big.friction_g == 1.0 and big.lateral_g == 1.0
    assert any("mu = 1" in w for w in big.warnings)


def test_class_a_without_data_takes_the_highest_class_speed() -> None:
    speed, klass = straight({"B": (40, 22.0), "C": (40, 26.0)})
    p = derive_profile(points([], []), np.full(40, 3.0), speed, klass, "r",
                       ProfileSettings(speed_quantile=1.0))
    assert p.speed_mps["A"] == pytest.approx(26.0)
    assert any("class A" in w and "class C" in w for w in p.warnings)
    assert any("accel_g is left to the gg circle" in w for w in p.warnings)


def test_derive_profile_refuses_what_it_cannot_derive() -> None:
    speed, klass = straight({"A": (40, 30.0)})
    with pytest.raises(InputError, match="no curve seconds"):
        derive_profile(points([], []), np.zeros(0), speed, klass, "r")
    with pytest.raises(InputError, match="no road class has 30"):
        derive_profile(points([], []), np.ones(5), *straight({"B": (10, 9.0)}), "r")
    with pytest.raises(ConfigError, match="rider name"):
        derive_profile(points([], []), np.ones(5), speed, klass, "bad name")


@pytest.mark.parametrize("bad", [{"quantile": 1.5}, {"speed_quantile": 0.2},
                                 {"min_seconds": 0}, {"floor_g": -1.0}, {"cap_margin": True}])
def test_settings_are_checked(bad: dict[str, object]) -> None:
    with pytest.raises(ConfigError):
        ProfileSettings(**bad)  # type: ignore[arg-type]


def test_toml_is_what_replay_parses() -> None:
    speed, klass = straight({"A": (40, 30.04), "C": (30, 15.0)})
    p = derive_profile(points([0.3] * 5 + [-0.7] * 5, [0.0] * 10), np.full(40, 0.6 * G_MPS2),
                       speed, klass, "tourer", ProfileSettings(speed_quantile=1.0))
    text = rider_toml(p)
    doc = tomllib.loads(text)
    assert doc == {"rider": {"name": "tourer", "lateral_g": 0.6, "friction_g": 0.7,
                             "accel_g": 0.3, "speed_mps": {"A": 30.0, "C": 15.0}}}
    assert "# warning: no braking" not in text and text.startswith("# Rider derived")


# -- from logs ----------------------------------------------------------------------------


def make_log(t: np.ndarray, v: np.ndarray, c: np.ndarray, cls: str, vehicle: str,
             start: datetime = datetime(2026, 5, 1, tzinfo=UTC)) -> ClassifiedLog:
    recs = tuple(SecondRecord(float(ti), float(vi), float(vi), cls, None,
                              None if math.isnan(ci) else float(ci))
                 for ti, vi, ci in zip(t, v, c, strict=True))
    return ClassifiedLog(make_log_id(vehicle, start, "0" * 64), vehicle, start,
                         float(len(recs)), float(v.sum()), VehicleModelRef("demo", "0" * 64),
                         {}, recs, (), histograms_from_records(recs))


def test_logs_are_pooled_and_the_name_is_the_vehicle() -> None:
    t, v, c = ride_records()
    logs = [make_log(t, v, c, "B", "bike-1"), make_log(t, v + 5.0, c, "A", "bike-1")]
    p = rider_profile_from_logs(logs, ProfileSettings(min_seconds=10, speed_quantile=1.0))
    assert p.name == "bike-1"
    assert p.counts["logs"] == 2 and p.counts["seconds"] == 40
    assert p.counts["gg_points"] == 38  # 19 per log, none between the logs
    assert p.speed_mps["A"] == pytest.approx(35.0, abs=0.01)
    assert p.speed_mps["B"] == pytest.approx(30.0, abs=0.01)
    assert p.lateral_g == pytest.approx((v[12:18] + 5.0).max() ** 2 / 80.0 / G_MPS2, rel=0.01)
    mixed = rider_profile_from_logs([logs[0], make_log(t, v, c, "A", "bike-2")],
                                    ProfileSettings(min_seconds=10))
    assert mixed.name == "derived"


def test_logs_without_motion_are_refused() -> None:
    t = np.arange(10, dtype=float)
    log = make_log(t, np.zeros(10), np.full(10, np.nan), "A", "bike-1")
    with pytest.raises(InputError, match="nothing to derive"):
        rider_profile_from_logs([log])
    with pytest.raises(InputError, match="no classified logs"):
        rider_profile_from_logs([])

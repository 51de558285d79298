"""Round trip: a known rider rides replay's planner, onboard classifies it, the rider comes back.

A track of straights and trapezoid curves (radii 25-700 m) on classes A-D
gets the known rider's speed profile from :func:`replay.speed.speed_profile`
(Eq. 4.12, the gg circle of Eq. 4.13, v(r) per class). That speed and the
lean ``atan(v^2 c / g)`` drive the half-vehicle over an ISO 8608 road of
each stretch's class (:func:`onboard.simulation.ride.simulate_ride`), the result is
classified like a real ride (:func:`onboard.pipeline.classify_signals`), and
:func:`onboard.rider_profile.rider_profile_from_logs` derives the rider,
which must match the known one within 5 % (the issue's acceptance figure),
load as a replay rider file and ride the track in the same time.
"""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pytest

from onboard.iso8608 import CLASSES
from onboard.pipeline import classify_signals
from onboard.rider_profile import ProfileSettings, RiderProfile, rider_profile_from_logs, rider_toml
from onboard.simulation.ride import simulate_ride
from onboard.simulation.road import piecewise_road
from onboard.vehicle import default_vehicle
from replay.riders import BUILTIN_RIDERS, Rider, load_rider
from replay.road import ClassLayout
from replay.speed import resample, speed_profile
from replay.trajectory import Trajectory, TrapezoidCurve

#: (class, length in m, curve radii in m): every class has curves and straights.
LEGS = (("A", 2400, (300, 120, 500)), ("B", 2000, (80, 200)), ("C", 1500, (40, 90)),
        ("D", 900, (25,)), ("B", 1500, (150, 60)), ("A", 1800, (250, 700)))
RIDDEN = ("A", "B", "C", "D")

RIDERS = {
    # thesis Table 4.5: friction_g = lateral_g = 0.68, no caps
    "advanced": BUILTIN_RIDERS["advanced"],
    # a circle wider than the curve threshold, and a gentle acceleration cap
    "sporty": Rider("sporty", 0.6, (38.0, 28.0, 19.0, 12.0, 12.0, 12.0, 12.0, 12.0),
                    friction_g=0.8, accel_g=0.3),
}


def track() -> tuple[ClassLayout, Trajectory]:
    curves, bounds, klass, pos, sign = [], [0.0], [], 0.0, 1.0
    for cls, length_m, radii in LEGS:
        spacing = length_m / len(radii)
        for i, r in enumerate(radii):
            curve_m = min(r, 0.45 * spacing)
            start = pos + spacing * (i + 0.5) - curve_m / 2
            curves.append(TrapezoidCurve(start, curve_m / 4, curve_m / 2, sign / r))
            sign = -sign
        pos += length_m
        bounds.append(pos)
        klass.append(CLASSES.index(cls))
    return ClassLayout(np.array(bounds), np.array(klass)), Trajectory(pos, curves)


def ride_and_derive(rider: Rider, settings: ProfileSettings | None = None) -> RiderProfile:
    layout, trajectory = track()
    series = resample(speed_profile(layout, trajectory, rider), trajectory, layout, fs_hz=1000.0)
    lengths = np.diff(layout.boundaries_m)
    lengths[-1] += 20.0  # road beyond the end for the rear wheel's last samples
    road = piecewise_road([(float(n), CLASSES[k]) for n, k in zip(lengths, layout.class_index,
                                                                  strict=True)], seed=3)
    vehicle = default_vehicle()
    # replay's curvature is positive to the left, onboard's lean positive to the right
    ride = simulate_ride(vehicle, road, series.speed_mps, fs_hz=100.0, sim_fs_hz=1000.0, seed=3,
                         curvature_1pm=-series.curvature_1pm, start_m=0.0)
    log = classify_signals(ride.signals(), vehicle, vehicle_id="known-bike",
                           start_time=datetime(2026, 5, 1, 8, 0, tzinfo=UTC),
                           source_digest="0" * 64)
    return rider_profile_from_logs([log], settings, rider.name)


@pytest.fixture(scope="module", params=sorted(RIDERS))
def case(request: pytest.FixtureRequest) -> tuple[Rider, RiderProfile]:
    rider = RIDERS[request.param]
    return rider, ride_and_derive(rider)


def test_derived_limits_come_back_within_5_percent(case: tuple[Rider, RiderProfile]) -> None:
    known, p = case
    assert p.lateral_g == pytest.approx(known.lateral_g, rel=0.05)
    assert p.friction_g == pytest.approx(known.friction_used_g, rel=0.05)
    g = 9.80665
    accel = p.friction_g if p.accel_g is None else p.accel_g
    brake = p.friction_g if p.brake_g is None else p.brake_g
    assert accel == pytest.approx(known.accel_mps2 / g, rel=0.05)
    assert brake == pytest.approx(known.brake_mps2 / g, rel=0.05)
    assert set(p.speed_mps) == set(RIDDEN)
    for cls in RIDDEN:
        assert p.speed_mps[cls] == pytest.approx(known.speed_mps[CLASSES.index(cls)], rel=0.05)
    assert p.counts["fitted_points"] > 0 and not p.warnings


def test_derived_toml_is_a_replay_rider_that_rides_the_track_alike(
        case: tuple[Rider, RiderProfile], tmp_path: Path) -> None:
    known, p = case
    path = tmp_path / "rider.toml"
    path.write_text(rider_toml(p), encoding="utf-8")
    derived = load_rider(path)
    assert derived.name == known.name
    assert derived.lateral_g == pytest.approx(p.lateral_g, abs=5e-4)
    assert derived.friction_used_g == pytest.approx(p.friction_g, abs=5e-4)
    d = CLASSES.index("D")
    assert derived.speed_mps[d + 1:] == (derived.speed_mps[d],) * (len(CLASSES) - d - 1)
    layout, trajectory = track()
    t_known = speed_profile(layout, trajectory, known).duration_s
    t_derived = speed_profile(layout, trajectory, derived).duration_s
    assert t_derived == pytest.approx(t_known, rel=0.01)


def test_without_the_fit_one_second_means_read_the_circle_low() -> None:
    # What 1-s sampling does: the sporty rider brakes at the full circle in
    # bursts of 1-2 s, which the plain difference of mean speeds smooths.
    plain = ride_and_derive(RIDERS["sporty"], ProfileSettings(fit_tolerance=0.0))
    assert plain.friction_g < 0.95 * RIDERS["sporty"].friction_used_g
    assert plain.lateral_g == pytest.approx(0.6, rel=0.05)  # curves hold their speed: unaffected

"""The classification chain: signals -> roughness + curves -> classified log."""

from __future__ import annotations

import itertools
from datetime import UTC, datetime

import numpy as np
import pytest

from onboard.classified_log import from_json_dict, to_json_dict, validate_classified_log
from onboard.errors import ConfigError
from onboard.pipeline import RideClassifier, classify_signals
from onboard.signals import UniformSignals
from onboard.simulation.ride import Leg, scenario_ride
from onboard.vehicle import default_vehicle

VEHICLE = default_vehicle()
START = datetime(2026, 5, 1, 8, 30, tzinfo=UTC)


@pytest.fixture(scope="module")
def ride():
    legs = [Leg(400, "B", 15.0), Leg(500, "D", 9.0, curve_radius_m=30.0, curve_length_m=90.0,
                                     curve_spacing_m=200.0)]
    return scenario_ride(VEHICLE, legs, seed=3)


def _log(signals: UniformSignals):
    return classify_signals(signals, VEHICLE, vehicle_id="bike-1", start_time=START,
                            source_digest="d1")


def test_log_is_valid_and_round_trips(ride) -> None:
    log = _log(ride.signals())
    doc = to_json_dict(log)
    assert validate_classified_log(doc) == []
    assert to_json_dict(from_json_dict(doc)) == doc
    assert doc["schema"] == "motoprofile.classified-log/1"
    assert len(doc["seconds"]) == int(ride.speed_mps.size // 200)


def test_log_content_matches_the_ride(ride) -> None:
    log = _log(ride.signals())
    # Distance: the integral of the speed signal (trapezoid vs. rectangle: < 0.1 %).
    assert log.distance_m == pytest.approx(ride.distance_m[-1], rel=1e-3)
    assert log.duration_s == pytest.approx(ride.speed_mps.size / 200.0)
    # Curves on the D leg: 30 m radius at 9 m/s (15 deg lean), alternating.
    assert len(log.curves) == 2
    assert {c.direction for c in log.curves} == {"left", "right"}
    for c in log.curves:
        assert 1 / c.max_curvature_1pm == pytest.approx(30.0, rel=0.05)
    # Classes: the truth on at least 95 % of the classified seconds.
    got = [r.road_class for r in log.seconds]
    truth = ["ABCDEFGH"[k] if k >= 0 else None for k in ride.true_class[: len(got)]]
    pairs = [(g, t) for g, t in zip(got, truth, strict=True) if g is not None]
    assert sum(g == t for g, t in pairs) / len(pairs) >= 0.95
    # Histograms count exactly the classified seconds (vertical) and the
    # seconds in curves (lateral).
    assert log.histograms.vertical.total_s == len(pairs)
    in_curve = sum(r.curvature_1pm is not None and (r.speed_mps or 0) >= 2.5
                   for r in log.seconds)
    assert log.histograms.lateral.total_s == in_curve > 0


def _chunks(sig: UniformSignals, cuts: list[int]) -> list[UniformSignals]:
    edges = [0, *cuts, sig.n_samples]
    return [UniformSignals(fs_hz=sig.fs_hz, t0_s=sig.t0_s + a / sig.fs_hz,
                           speed_mps=sig.speed_mps[a:b], susp_front_m=sig.susp_front_m[a:b],
                           susp_rear_m=sig.susp_rear_m[a:b], lean_rad=sig.lean_rad[a:b])
            for a, b in itertools.pairwise(edges)]


@pytest.mark.parametrize("cuts", [[1], [199], [200], [12345], [5000, 5001, 40000],
                                  list(range(0, 60000, 777))])
def test_streaming_gives_the_same_log(ride, cuts) -> None:
    whole = to_json_dict(_log(ride.signals()))
    chain = RideClassifier(VEHICLE, 200.0, vehicle_id="bike-1", start_time=START,
                           source_digest="d1")
    released = []
    for part in _chunks(ride.signals(), [c for c in cuts if c < ride.speed_mps.size]):
        released += chain.push(part)
    log = chain.finish()
    assert to_json_dict(log) == whole
    assert len(released) <= len(log.seconds)


def test_rejections_are_carried_into_the_log(ride) -> None:
    sig = ride.signals()
    sig = UniformSignals(fs_hz=sig.fs_hz, t0_s=0.0, speed_mps=sig.speed_mps,
                         susp_front_m=sig.susp_front_m, susp_rear_m=sig.susp_rear_m,
                         lean_rad=sig.lean_rad, rejections={"speed_mps/negative": 3})
    log = _log(sig)
    assert log.rejected_frames == {"speed_mps/negative": 3}


def test_a_ride_that_never_moves() -> None:
    n = 200 * 30
    z = np.zeros(n)
    log = _log(UniformSignals(fs_hz=200.0, t0_s=0.0, speed_mps=z, susp_front_m=z + 0.04,
                              susp_rear_m=z + 0.05, lean_rad=z))
    assert validate_classified_log(to_json_dict(log)) == []
    assert log.unclassified_seconds == {"standstill": 30}
    assert log.distance_m == 0.0 and log.histograms.vertical.total_s == 0


def test_wrong_rate_and_naive_time() -> None:
    with pytest.raises(ConfigError, match="timezone"):
        RideClassifier(VEHICLE, 200.0, vehicle_id="x", start_time=datetime(2026, 1, 1),
                       source_digest="d")
    chain = RideClassifier(VEHICLE, 200.0, vehicle_id="x", start_time=START, source_digest="d")
    z = np.zeros(10)
    with pytest.raises(ConfigError, match=r"100\.0 Hz"):
        chain.push(UniformSignals(fs_hz=100.0, t0_s=0.0, speed_mps=z, susp_front_m=z,
                                  susp_rear_m=z, lean_rad=z))

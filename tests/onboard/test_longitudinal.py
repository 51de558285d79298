"""Longitudinal acceleration per second from the speed signal, and its histogram (issue 20)."""

from __future__ import annotations

from datetime import UTC, datetime

import numpy as np
import pytest

from onboard.classified_log import (
    from_json_dict,
    log_notes,
    summarise,
    to_json_dict,
    validate_classified_log,
)
from onboard.errors import ConfigError, InputError
from onboard.histograms import LONGITUDINAL_ROWS_MPS2, longitudinal_row_index
from onboard.longitudinal import LongitudinalEstimator, second_accelerations
from onboard.pipeline import classify_signals
from onboard.simulation.ride import Leg, scenario_ride
from onboard.vehicle import default_vehicle

FS = 200


def test_a_linear_speed_gives_its_slope_exactly() -> None:
    # v = 10 + 2.5 t: every whole second has the slope 2.5 m/s^2; the partial one is dropped
    t = np.arange(int(4.5 * FS)) / FS
    a = second_accelerations(10.0 + 2.5 * t, FS)
    assert a.tolist() == [2.5, 2.5, 2.5, 2.5]


def test_gaps_and_standstill_give_none() -> None:
    v = np.full(4 * FS, 12.0)
    v[FS: FS + FS // 2 + 1] = np.nan  # second 1: fewer than half of its samples finite
    v[2 * FS: 3 * FS] = 1.0  # second 2: slower than 2.5 m/s throughout
    a = second_accelerations(v, FS)
    assert a[0] == 0.0 and np.isnan(a[1]) and np.isnan(a[2]) and a[3] == 0.0


def test_streaming_is_chunk_invariant() -> None:
    rng = np.random.default_rng(4)
    v = 15.0 + np.cumsum(rng.normal(0.0, 0.02, 10 * FS))
    whole = second_accelerations(v, FS)
    est = LongitudinalEstimator(FS)
    parts = [est.push(c) for c in np.split(v, [1, 199, 200, 777, 1500])]
    assert est.finish().accel_mps2.size == 0
    got = np.concatenate([p.accel_mps2 for p in parts])
    idx = np.concatenate([p.second_index for p in parts])
    np.testing.assert_array_equal(got, whole)
    assert idx.tolist() == list(range(10))
    with pytest.raises(InputError, match="push after finish"):
        est.push(v)
    with pytest.raises(ConfigError, match="whole number"):
        LongitudinalEstimator(199.5)


def test_rows_nearest_centre_ties_to_the_larger_magnitude() -> None:
    step = 0.2 * 9.81
    assert LONGITUDINAL_ROWS_MPS2[0] == pytest.approx(-9.81) and LONGITUDINAL_ROWS_MPS2[5] == 0
    idx = longitudinal_row_index(np.array([0.0, 0.09 * 9.81, 0.5 * step, -0.5 * step, -30.0,
                                           30.0, np.nan]))
    assert idx.tolist() == [5, 5, 6, 4, 0, 10, -1]


@pytest.fixture(scope="module")
def log():
    # A ride from standstill to standstill: accelerating at 1.5 m/s^2, braking at 2.5 m/s^2
    # (onboard.simulation.ride.scenario_ride), cruising at 15 m/s between.
    ride = scenario_ride(default_vehicle(), [Leg(600, "B", 15.0)], seed=2)
    return classify_signals(ride.signals(), default_vehicle(), vehicle_id="bike-1",
                            start_time=datetime(2026, 5, 1, tzinfo=UTC), source_digest="d")


def test_the_pipeline_counts_braking_and_acceleration(log) -> None:
    lon = log.histograms.longitudinal
    assert lon is not None
    counts = lon.counts_array()
    # 1.5 m/s^2 is nearest +0.2 g (1.96 m/s^2; row 6), 2.5 m/s^2 braking nearest -0.2 g (row 4)
    assert counts[6].sum() >= 5 and counts[4].sum() >= 3
    assert counts[:4].sum() == 0 and counts[7:].sum() == 0
    accel = [r.accel_lon_mps2 for r in log.seconds if r.accel_lon_mps2 is not None]
    assert max(accel) == pytest.approx(1.5, abs=0.05)
    assert min(accel) == pytest.approx(-2.5, abs=0.05)
    assert lon.total_s == sum((r.speed_mps or 0) >= 2.5 for r in log.seconds
                              if r.accel_lon_mps2 is not None)
    assert log_notes(log) == []
    assert "s braking" in summarise(log)


def test_an_older_log_without_it_validates_and_says_so(log) -> None:
    doc = to_json_dict(log)
    assert "longitudinal" in doc["histograms"]
    del doc["histograms"]["longitudinal"]
    for rec in doc["seconds"]:
        rec.pop("accel_lon_mps2", None)
    assert validate_classified_log(doc) == []
    old = from_json_dict(doc)
    assert old.histograms.longitudinal is None
    (note,) = log_notes(old)
    assert log_notes(doc) == [note] and "unmeasured" in note
    assert note in summarise(old)
    assert "longitudinal" not in to_json_dict(old)["histograms"]

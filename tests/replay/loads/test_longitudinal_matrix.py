"""Longitudinal damage-score matrices: a standard braking or acceleration per cell (issue 20)."""

from __future__ import annotations

from datetime import UTC, datetime

import numpy as np
import pytest

from onboard.damage_matrix import to_json_dict, validate_damage_matrix
from onboard.histograms import LONGITUDINAL_ROWS_MPS2
from onboard.pipeline import classify_signals
from onboard.signals import UniformSignals
from onboard.vehicle import default_vehicle
from replay.loads import LoadModel
from replay.loads.longitudinal import (
    CRUISE_ROW,
    LONGITUDINAL_LOADS,
    counted_seconds,
    speed_profile,
)
from replay.loads.matrix import MatrixSettings, build_matrix_set

VEHICLE = default_vehicle()
MODEL = LoadModel.default(VEHICLE)


@pytest.fixture(scope="module")
def smooth():
    return build_matrix_set(MODEL, MatrixSettings(seeds=1, road_class=None),
                            kind="longitudinal")


def test_documents_and_the_tyre_forces_follow_the_manoeuvre(smooth) -> None:
    m = smooth.matrices
    assert set(m) == set(LONGITUDINAL_LOADS)
    for load in m:
        assert validate_damage_matrix(to_json_dict(m[load]["median"])) == []
    front = m["fx_front_n"]["median"].values_array()
    rear = m["fx_rear_n"]["median"].values_array()
    # the model drives at the rear and brakes with both wheels (brake_front_share)
    assert (front[CRUISE_ROW:] == 0).all() and (front[:CRUISE_ROW] > 0).all()
    assert (rear[:CRUISE_ROW] > 0).all() and (rear[CRUISE_ROW + 1:] > 0).all()
    # harder braking or acceleration: more damage, in every speed column
    for a in (front[:CRUISE_ROW + 1], rear[:CRUISE_ROW + 1]):
        assert (np.diff(a, axis=0) <= 0).all()
    assert (np.diff(rear[CRUISE_ROW:], axis=0) >= 0).all()
    # load transfer: braking loads the front wheel, accelerating unloads it (5 m/s column)
    fz = m["fz_front_n_longitudinal"]["median"].values_array()[:, 0]
    assert fz[0] > fz[CRUISE_ROW] and fz[-1] > fz[CRUISE_ROW]
    assert np.isnan(smooth.counted_s).sum() == 0 and smooth.counted_s[CRUISE_ROW].tolist() == [
        1.0] * 12


def test_one_count_is_a_second_and_a_ride_of_known_brakings_is_counted_so() -> None:
    # K pairs of a standard braking and acceleration at 0.4 g around 20 m/s, through the
    # onboard pipeline: the longitudinal histogram counts, outside the 0 g row, the seconds
    # s_ij that divide d_ij (phase-averaged: the manoeuvres start at different fractions of
    # the log's second clock).
    a, v, pairs, fs = LONGITUDINAL_ROWS_MPS2[CRUISE_ROW - 2], 20.0, 8, 200
    pieces = []
    for k in range(pairs):
        for sign in (1.0, -1.0):
            lead = 2.0 + (2 * k + (sign < 0)) * 0.0625
            _, speed, _ = speed_profile(sign * a, v, lead, lead + 3.0 + 3.0, 1.0 / fs)
            pieces.append(speed[:-1])
    speed = np.concatenate(pieces)
    assert np.abs(np.diff(speed)).max() < 0.05  # one continuous ride
    zeros = np.zeros(speed.size)
    log = classify_signals(
        UniformSignals(fs_hz=fs, t0_s=0.0, speed_mps=speed, susp_front_m=zeros,
                       susp_rear_m=zeros, lean_rad=zeros),
        VEHICLE, vehicle_id="bike-1", start_time=datetime(2026, 5, 1, tzinfo=UTC),
        source_digest="longitudinal-unit")
    counts = log.histograms.longitudinal.counts_array()
    moving = counts.sum() - counts[CRUISE_ROW].sum()
    want = pairs * (counted_seconds(a, v) + counted_seconds(-a, v))
    assert moving == pytest.approx(want, rel=0.15)
    assert counts[: CRUISE_ROW - 3].sum() == 0 and counts[CRUISE_ROW + 3:].sum() == 0

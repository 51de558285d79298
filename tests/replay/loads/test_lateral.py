"""Lateral damage-score matrices from the built-in cornering model (issue 20).

References: thesis Table 5.2 (curvature rows c_i = g / v_i^2, the 78 cells J(i) with
v_j^2 c_i <= 1 g of Eq. 5.6), Table 5.3 (the MBS matrix that was not plausible), Section
5.4 (the standard curve: 1 s in, 1 s held, 1 s out).
"""

from __future__ import annotations

from datetime import UTC, datetime

import numpy as np
import pytest

from onboard.damage_matrix import to_json_dict, validate_damage_matrix
from onboard.histograms import LATERAL_ROWS_1PM, SPEED_BINS_MPS, lateral_valid_cells
from onboard.pipeline import classify_signals, curve_config_for
from onboard.signals import UniformSignals
from onboard.vehicle import default_vehicle
from replay.loads import LoadModel
from replay.loads.cornering import cornering_state
from replay.loads.lateral import (
    LATERAL_LOADS,
    counted_seconds,
    curvature_profile,
    manoeuvre_seconds_by_row,
    simulate_lateral_cell,
)
from replay.loads.matrix import MatrixSettings, build_matrix_set

VEHICLE = default_vehicle()
MODEL = LoadModel.default(VEHICLE)
VALID = lateral_valid_cells()


def _fy_front(road_class: str | None):
    built = build_matrix_set(MODEL, MatrixSettings(seeds=1, road_class=road_class),
                             kind="lateral", loads=("fy_front_n",))
    return built, built.matrices["fy_front_n"]["median"].values_array()


@pytest.fixture(scope="module")
def smooth():
    return _fy_front(None)


@pytest.fixture(scope="module")
def road_a():
    return _fy_front("A")


def _rises_along_rows_and_columns(a: np.ndarray) -> list[str]:
    """Cells breaking 'non-decreasing with speed along a row and with curvature up a
    column' (row 0 is the largest curvature), over the valid cells."""
    bad = []
    for i in range(12):
        for j in range(12):
            if not VALID[i, j]:
                continue
            if j + 1 < 12 and VALID[i, j + 1] and a[i, j + 1] < a[i, j]:
                bad.append(f"row {i}: {SPEED_BINS_MPS[j + 1]} m/s below {SPEED_BINS_MPS[j]}")
            if i >= 1 and VALID[i - 1, j] and a[i - 1, j] < a[i, j]:
                bad.append(f"column {j}: row {i - 1} below row {i}")
    return bad


def _diagonal(a: np.ndarray) -> np.ndarray:
    return np.array([a[i, i] for i in range(12)])  # v_i^2 c_i = 1 g


def test_cells_are_exactly_j_of_i_and_valid_documents(smooth) -> None:
    built, a = smooth
    assert np.array_equal(np.isfinite(a), VALID) and VALID.sum() == 78
    m = built.matrices["fy_front_n"]["median"]
    assert m.kind == "lateral" and validate_damage_matrix(to_json_dict(m)) == []
    assert np.isfinite(built.counted_s[VALID]).all() and np.isnan(built.counted_s[~VALID]).all()
    assert set(built.categories["fy_front_n"][~VALID]) == {""}


def test_plausible_on_a_smooth_road(smooth) -> None:
    # Item 3 of issue 20: every row and column rises, and the 1 g diagonal agrees within
    # a factor of 1.5. Measured: within 1.1 % (the same load cycle 0 -> m g -> 0 at every
    # speed; what differs is the seconds the onboard unit counts of it).
    _, a = smooth
    assert _rises_along_rows_and_columns(a) == []
    diag = _diagonal(a)
    assert diag.max() / diag.min() <= 1.5
    assert diag.max() / diag.min() == pytest.approx(1.0, abs=0.02)


def test_on_a_rough_road_the_diagonal_rises_with_the_roughness(smooth, road_a) -> None:
    # Where physics says otherwise: on an ISO 8608 class A road (the default) rows and
    # columns still rise, but the 1 g diagonal spreads beyond 1.5 because the road's
    # roughness, whose damage rises with speed as in the vertical matrices, acts on
    # F_y = F_z a_y / g. The excess over the smooth road is the roughness' share:
    # it is >= 1 in every diagonal cell and far larger at 60 m/s than at 5 m/s.
    _, a = road_a
    assert _rises_along_rows_and_columns(a) == []
    rough, flat = _diagonal(a), _diagonal(smooth[1])
    assert rough.max() / rough.min() > 1.5
    excess = rough / flat
    assert (excess >= 1.0).all()
    assert excess[-1] > 3.0 * excess[0]


def test_one_count_is_a_second_and_a_ride_of_known_curves_is_counted_so() -> None:
    # A ride of K standard curves of cell (row 3: 0.0245 1/m, 15 m/s: 0.56 g) through the
    # onboard pipeline: the lateral histogram counts seconds, and the seconds it counts
    # per curve are s_ij, the divisor of d_ij (phase-averaged: the curves start at
    # different fractions of the log's second clock).
    i, v, k_curves, period_s = 3, 15.0, 12, 9.37
    c_i = LATERAL_ROWS_1PM[i]
    fs = 200
    t = np.arange(round((k_curves * period_s + 4.0) * fs)) / fs
    c = np.zeros(t.size)
    for k in range(k_curves):
        c += curvature_profile(v * t, v * (3.0 + k * period_s), v, c_i)
    lean = cornering_state(np.full(t.size, v), c, tyre_crown_radius_m=VEHICLE.tyre_crown_radius_m,
                           cog_height_m=VEHICLE.cog_height_m).lean_rad
    zeros = np.zeros(t.size)
    log = classify_signals(
        UniformSignals(fs_hz=fs, t0_s=0.0, speed_mps=np.full(t.size, v), susp_front_m=zeros,
                       susp_rear_m=zeros, lean_rad=lean),
        VEHICLE, vehicle_id="bike-1", start_time=datetime(2026, 5, 1, tzinfo=UTC),
        source_digest="lateral-unit")
    assert len(log.curves) == k_curves
    counts = log.histograms.lateral.counts_array()
    j = SPEED_BINS_MPS.index(v)
    assert counts.sum() == counts[:, j].sum()  # one speed: one column
    s_ij = counted_seconds(c_i, v, VEHICLE, curve_config_for(VEHICLE))
    assert counts[:, j].sum() / k_curves == pytest.approx(s_ij, rel=0.1)
    by_row = manoeuvre_seconds_by_row(c_i, v, VEHICLE, curve_config_for(VEHICLE))
    np.testing.assert_allclose(counts[:, j] / k_curves, by_row, atol=0.35)
    # d_ij is that curve's damage per counted second: s_ij d_ij is the damage of the
    # whole standard curve (its 3 s), for every lateral load.
    built = build_matrix_set(MODEL, MatrixSettings(seeds=1, road_class=None), kind="lateral")
    cell = simulate_lateral_cell(MODEL, i, v, 0, MatrixSettings(seeds=1, road_class=None))
    for load in LATERAL_LOADS:
        d_ij = built.matrices[load]["median"].values_array()[i, j]
        assert built.counted_s[i, j] * d_ij == pytest.approx(cell.damage_per_window[load][0],
                                                             rel=1e-9)


def test_cache_executor_and_service_rule_as_for_the_vertical_kind(tmp_path) -> None:
    # Item 2 of issue 20: the same cache (the kind is part of the key), executors and
    # service rule. A measured service limit on F_y front makes the cells of high lateral
    # acceleration special (null); on a smooth road F_y front = F_z,front a_y / g, so the
    # special cells are exactly those above one lateral acceleration.
    from replay.executor import open_executor
    from replay.loads.matrix import cell_key

    limit = 0.6 * MODEL.static_loads_n()[0]  # F_y front at about 0.6 g
    settings = MatrixSettings(seeds=1, road_class=None, service_limits_n={"fy_front_n": limit})
    first: dict[str, int] = {}
    with open_executor("local:2") as ex:
        a = build_matrix_set(MODEL, settings, kind="lateral", cache_dir=tmp_path, executor=ex,
                             counts=first)
    again: dict[str, int] = {}
    b = build_matrix_set(MODEL, settings, kind="lateral", cache_dir=tmp_path, counts=again)
    assert first["simulated"] == 78 and again == {"cells": 78, "from_cache": 78, "simulated": 0}
    for load in a.matrices:
        np.testing.assert_array_equal(a.matrices[load]["median"].values_array(),
                                      b.matrices[load]["median"].values_array())
    assert cell_key(MODEL, settings, 3, 15.0, 0, kind="lateral") != cell_key(
        MODEL, settings, 3, 15.0, 0)
    cat = a.categories["fy_front_n"]
    accel_g = np.outer(LATERAL_ROWS_1PM, np.square(SPEED_BINS_MPS)) / 9.81
    special = (cat == "special") & VALID
    assert 0 < special.sum() < 78 and set(cat[VALID]) == {"service", "special"}
    assert accel_g[special].min() > accel_g[VALID & (cat == "service")].max()
    m = a.matrices["fy_front_n"]["median"].values_array()
    assert np.isnan(m[special]).all() and np.isfinite(m[VALID & ~special]).all()
    assert a.service_limits_n == {"fy_front_n": limit}

"""Tests of onboard.signals and onboard.resample: validation, resampling, streaming, CSV."""

from __future__ import annotations

import dataclasses
import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from onboard.errors import ConfigError, InputError, SignalError
from onboard.signals import (
    CANONICAL,
    OPTIONAL,
    Resampler,
    UniformSignals,
    check_units,
    concat,
    read_decoded_csv,
    write_decoded_csv,
)

HEADER = "t_s,speed_mps,susp_front_m,susp_rear_m,lean_rad"


def bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def assert_same(a: UniformSignals, b: UniformSignals) -> None:
    """Bitwise equal samples, equal counts and gaps."""
    assert a.fs_hz == b.fs_hz
    assert a.n_samples == b.n_samples
    if a.n_samples:
        assert a.t0_s == b.t0_s
    for q in CANONICAL:
        np.testing.assert_array_equal(bits(a.channel(q)), bits(b.channel(q)), err_msg=q)
    assert sorted(a.extra) == sorted(b.extra)
    for q in a.extra:
        np.testing.assert_array_equal(bits(a.extra[q]), bits(b.extra[q]), err_msg=q)
    assert a.rejections == b.rejections
    assert a.gaps == b.gaps


def resample(t, values, splits=(), **kwargs) -> UniformSignals:
    """Push ``values`` (shared times ``t``) in pieces cut at ``splits``, then finish."""
    r = Resampler(**kwargs)
    edges = [0, *splits, len(t)]
    parts = [
        r.push(t[a:b], {q: v[a:b] for q, v in values.items()})
        for a, b in itertools.pairwise(edges)
    ]
    parts.append(r.finish())
    return concat(parts)


def ride(t: np.ndarray) -> dict[str, np.ndarray]:
    """Plausible canonical values at times t (s)."""
    return {
        "speed_mps": 15.0 + 2.0 * np.sin(0.5 * t),
        "susp_front_m": 0.04 + 0.01 * np.sin(7.0 * t),
        "susp_rear_m": 0.03 + 0.01 * np.cos(5.0 * t),
        "lean_rad": 0.3 * np.sin(0.8 * t),
    }


def messy_input() -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """24 irregular samples with every kind of defect."""
    rng = np.random.default_rng(7)
    t = np.cumsum(rng.uniform(0.003, 0.02, 24))
    t[12:] += 0.2  # a gap between samples 11 and 12
    t[5] = t[4]  # repeated time stamp
    t[15] = t[13] - 0.01  # time going backwards
    t[18] = np.nan  # time not finite
    values = ride(t)
    values["speed_mps"][3] = np.nan
    values["speed_mps"][7] = -1.0
    values["speed_mps"][20] = 130.0
    values["susp_front_m"][8] = np.inf
    values["susp_rear_m"][10] = 0.7
    values["lean_rad"][21] = -1.3
    return t, values


# --- data model -----------------------------------------------------------------


def test_uniform_signals_properties():
    z = np.zeros(4)
    s = UniformSignals(200.0, 1.5, z, z, z, z, extra={"lat_deg": z})
    assert s.n_samples == 4
    assert s.duration_s == 4 / 200.0
    np.testing.assert_array_equal(s.t_s, 1.5 + np.arange(4) / 200.0)
    assert s.channel("lat_deg") is s.extra["lat_deg"]
    assert not s.has_motion
    with pytest.raises(InputError, match="no channel 'fz_rear_n'"):
        s.channel("fz_rear_n")
    with pytest.raises(InputError, match="same length"):
        UniformSignals(200.0, 0.0, z, z, z, np.zeros(3))
    with pytest.raises(InputError, match="not one of"):
        UniformSignals(200.0, 0.0, z, z, z, z, extra={"yaw_rps": z})


def test_concat_checks_parts():
    z = np.zeros(2)
    a = UniformSignals(10.0, 0.0, z, z, z, z, rejections={"speed_mps/negative": 1})
    b = UniformSignals(10.0, 0.2, z, z, z, z, rejections={"speed_mps/negative": 2})
    joined = concat([a, b])
    assert joined.n_samples == 4
    assert joined.rejections == {"speed_mps/negative": 3}
    with pytest.raises(InputError, match="not consecutive"):
        concat([a, UniformSignals(10.0, 0.3, z, z, z, z)])
    with pytest.raises(InputError, match="sampled at"):
        concat([a, UniformSignals(20.0, 0.2, z, z, z, z)])
    with pytest.raises(InputError, match="at least one"):
        concat([])


# --- resampling -------------------------------------------------------------------


def test_interpolation_hand_example():
    # grid 0, 0.05, 0.1 between samples (0, 0) and (0.1, 1): 0, 0.5, 1 by hand
    t = np.array([0.0, 0.1])
    out = resample(t, {q: np.array([0.0, 0.1]) for q in CANONICAL}, fs_hz=20.0)
    np.testing.assert_allclose(out.speed_mps, [0.0, 0.05, 0.1], rtol=0, atol=1e-15)
    assert out.t0_s == 0.0
    assert out.rejections == {}
    assert out.gaps == []


def test_linear_signal_stays_exact_on_irregular_times():
    rng = np.random.default_rng(1)
    t = 3.0 + np.cumsum(rng.uniform(0.001, 0.03, 400))
    slopes = {"speed_mps": 2.0, "susp_front_m": 0.01, "susp_rear_m": -0.02, "lean_rad": 0.05}
    values = {q: 0.1 + m * (t - 3.0) for q, m in slopes.items()}
    out = resample(t, values, fs_hz=200.0)
    assert out.t0_s == t[0]
    assert out.t_s[-1] <= t[-1] < out.t_s[-1] + 1 / 200.0
    for q, m in slopes.items():
        # linear interpolation of a straight line is exact up to rounding
        expected = 0.1 + m * (out.t_s - 3.0)
        np.testing.assert_allclose(out.channel(q), expected, rtol=1e-12, atol=1e-14)


def test_gap_is_nan_and_reported():
    # spacing 0.125 s is exactly representable: equal to max_gap_s interpolates
    t = np.array([0.0, 0.125, 0.25, 0.625, 0.75])
    v = np.array([0.0, 1.0, 2.0, 5.0, 6.0]) * 0.01
    out = resample(t, dict.fromkeys(CANONICAL, v), fs_hz=16.0, max_gap_s=0.125)
    grid = out.t_s
    inside = (grid > 0.25) & (grid < 0.625)
    assert np.all(np.isnan(out.speed_mps[inside]))
    np.testing.assert_allclose(out.speed_mps[~inside], 0.08 * grid[~inside], rtol=1e-12)
    assert out.gaps == [(0.25, 0.625)]


def test_value_rejections_are_counted_and_not_interpolated_across():
    t = np.arange(11) / 100.0  # sample i is grid point 2i exactly
    values = {q: np.full(11, 0.1) for q in CANONICAL}
    values["speed_mps"] = np.full(11, 10.0)
    values["speed_mps"][[2, 5, 8]] = [np.nan, -0.5, 100.5]
    values["speed_mps"][10] = 100.0  # the limit itself is valid
    values["susp_front_m"][3] = np.inf
    values["susp_rear_m"][4] = -0.51
    values["lean_rad"][[6, 7]] = [1.25, -1.2]
    out = resample(t, values, fs_hz=200.0)
    assert out.rejections == {
        "speed_mps/not_finite": 1,
        "speed_mps/negative": 1,
        "speed_mps/out_of_range": 1,
        "susp_front_m/not_finite": 1,
        "susp_rear_m/out_of_range": 1,
        "lean_rad/out_of_range": 1,
    }
    k = np.arange(out.n_samples)  # grid k sits on sample k // 2 when k is even
    bad_speed = (k > 2) & (k < 6) | (k > 8) & (k < 12) | (k > 14) & (k < 18)
    assert np.all(np.isnan(out.speed_mps[bad_speed]))
    assert np.all(out.speed_mps[~bad_speed][:-2] == 10.0)
    assert out.speed_mps[-2:].tolist() == [55.0, 100.0]
    assert np.isnan(out.lean_rad[[11, 12, 13]]).all()
    assert out.lean_rad[14] == -1.2
    assert out.gaps == []


def test_time_rejections_keep_the_first_sample():
    t = np.array([0.0, 0.01, 0.01, 0.02, 0.015, 0.018, np.nan, 0.03])
    v = np.array([1.0, 2.0, 9.0, 3.0, 9.0, 9.0, 9.0, 4.0]) * 0.01
    out = resample(t, dict.fromkeys(CANONICAL, v), fs_hz=100.0)
    np.testing.assert_allclose(out.susp_front_m, [0.01, 0.02, 0.03, 0.04], rtol=1e-12)
    assert out.rejections == {
        f"{q}/{r}": n
        for q in CANONICAL
        for r, n in (("time_not_increasing", 3), ("time_not_finite", 1))
    }


def test_per_quantity_rates_and_release_horizon():
    r = Resampler(fs_hz=100.0)
    rates = {"speed_mps": 50.0, "susp_front_m": 500.0, "susp_rear_m": 333.0, "lean_rad": 100.0}
    slope = {"speed_mps": 3.0, "susp_front_m": 0.01, "susp_rear_m": 0.02, "lean_rad": 0.1}
    stamps = {
        q: 0.001 * (i + 1) + np.arange(0, 2.0, 1 / f) for i, (q, f) in enumerate(rates.items())
    }
    parts = []
    for q in CANONICAL:  # everything but speed to the end, speed to 1 s only
        tq = stamps[q] if q != "speed_mps" else stamps[q][stamps[q] <= 1.0]
        parts.append(r.push_quantity(q, tq, 0.05 + slope[q] * tq))
    assert parts[-1].t0_s == 0.001  # the earliest first sample of all
    assert parts[-1].t_s[-1] <= stamps["speed_mps"][stamps["speed_mps"] <= 1.0][-1]
    assert sum(p.n_samples for p in parts[:-1]) == 0  # nothing before all had begun
    tq = stamps["speed_mps"][stamps["speed_mps"] > 1.0]
    parts.append(r.push_quantity("speed_mps", tq, 0.05 + 3.0 * tq))
    parts.append(r.finish())
    out = concat(parts)
    for q in CANONICAL:
        inside = (out.t_s >= stamps[q][0]) & (out.t_s <= stamps[q][-1])
        assert np.all(np.isnan(out.channel(q)[~inside]))  # outside its samples
        np.testing.assert_allclose(
            out.channel(q)[inside], 0.05 + slope[q] * out.t_s[inside], rtol=1e-12
        )


def test_canonical_quantity_left_out_is_nan_and_not_waited_for():
    r = Resampler(fs_hz=100.0, quantities=("speed_mps", "lat_deg"))
    t = np.arange(5) * 0.01
    out = r.push(t, {"speed_mps": np.full(5, 10.0), "lat_deg": np.full(5, 48.0)})
    assert out.n_samples == 5
    assert np.isnan(out.lean_rad).all()
    assert list(out.extra) == ["lat_deg"]


def test_configuration_and_usage_errors():
    with pytest.raises(ConfigError, match="fs_hz"):
        Resampler(fs_hz=0.0)
    with pytest.raises(ConfigError, match="quantities"):
        Resampler(quantities=("speed_mps", "yaw_rps"))
    with pytest.raises(ConfigError, match="max_gap_s"):
        Resampler(max_gap_s=-1.0)
    with pytest.raises(ConfigError, match="not resampled"):
        Resampler(max_gap_s={"fz_rear_n": 1.0})
    r = Resampler()
    with pytest.raises(InputError, match="not resampled here"):
        r.push_quantity("lat_deg", np.zeros(1), np.zeros(1))
    with pytest.raises(InputError, match="same length"):
        r.push_quantity("speed_mps", np.zeros(2), np.zeros(3))
    with pytest.raises(InputError, match="not resampled here"):
        r.push(np.zeros(1), {"speed_mps": np.ones(1), "lat_deg": np.ones(1)})
    out = r.push(np.zeros(1), {"speed_mps": np.ones(1)})  # t=0 again: not taken before
    assert out.rejections == {}
    r.finish()
    with pytest.raises(InputError, match="finished"):
        r.push_quantity("speed_mps", np.zeros(1), np.zeros(1))


@pytest.mark.timeout(60)
def test_a_time_stamp_far_in_the_future_does_not_hang():
    # Issue 15 item 11: a last row with t_s = 1e300 made _last_k loop for ever.
    r = Resampler(fs_hz=200.0, quantities=("speed_mps",))
    t = np.array([0.0, 0.005, 0.01, 1e300])
    out = concat([r.push(t, {"speed_mps": np.full(4, 10.0)}), r.finish()])
    assert out.n_samples == 3
    assert out.rejections == {"speed_mps/time_out_of_range": 1}


def test_absurd_rates_are_refused():
    # Issue 15 item 12: --fs-hz 1e9 gave a MemoryError.
    for fs in (1e9, 10_001.0, float("inf")):
        with pytest.raises(ConfigError, match="up to 10000"):
            Resampler(fs_hz=fs)
    Resampler(fs_hz=10_000.0)


@settings(max_examples=60, deadline=None)
@given(limit=st.integers(1, 300), seed=st.integers(0, 2**16),
       jump_s=st.sampled_from([0.0, 0.3, 2.0]))
def test_bounded_parts_join_to_one_push(limit, seed, jump_s):
    """iter_push/iter_finish in parts of at most ``limit`` points = push/finish, bitwise."""
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.001, 0.02, 200))
    t[100:] += jump_s  # a gap, wider or narrower than max_gap_s
    v = {"speed_mps": rng.uniform(0, 30, 200), "lean_rad": rng.uniform(-1, 1, 200)}
    qs = ("speed_mps", "lean_rad")
    whole = resample(t, v, splits=(70,), fs_hz=100.0, quantities=qs)
    r = Resampler(fs_hz=100.0, quantities=qs)
    parts = [*r.iter_push(t[:70], {q: x[:70] for q, x in v.items()}, limit),
             *r.iter_push(t[70:], {q: x[70:] for q, x in v.items()}, limit),
             *r.iter_finish(limit)]
    assert max(p.n_samples for p in parts) <= limit
    assert_same(concat(parts), whole)


# --- streaming --------------------------------------------------------------------


def test_chunk_invariance_at_every_split_point():
    t, values = messy_input()
    values["fz_front_n"] = 1500.0 + 10.0 * t
    kw = {"fs_hz": 200.0, "quantities": (*CANONICAL, "fz_front_n")}
    whole = resample(t, values, **kw)
    assert whole.gaps and whole.rejections  # the input exercises both
    n = len(t)
    for i in range(n + 1):
        for j in range(i, n + 1):
            assert_same(resample(t, values, (i, j), **kw), whole)


def test_chunk_invariance_of_per_quantity_pushes():
    rates = {"speed_mps": 50.0, "susp_front_m": 400.0, "susp_rear_m": 130.0, "lean_rad": 90.0}
    data = {}
    for i, (q, f) in enumerate(rates.items()):
        tq = 0.003 * i + np.arange(0, 0.6, 1 / f)
        tq[len(tq) // 2 :] += 0.15  # a gap in each, at different times
        data[q] = (tq, ride(tq)[q])
    r = Resampler(fs_hz=100.0)
    whole = concat([*(r.push_quantity(q, *data[q]) for q in CANONICAL), r.finish()])
    assert len(whole.gaps) == 4
    for chunk in (1, 2, 3, 7, 50):
        for order in (CANONICAL, CANONICAL[::-1]):
            r = Resampler(fs_hz=100.0)
            parts = []
            for start in range(0, 240, chunk):
                for q in order:
                    tq, vq = data[q]
                    piece = slice(start, start + chunk)
                    parts.append(r.push_quantity(q, tq[piece], vq[piece]))
            parts.append(r.finish())
            assert_same(concat(parts), whole)


@settings(max_examples=150, deadline=None)
@given(
    steps=st.lists(
        st.one_of(
            st.floats(0.0005, 0.03),
            st.sampled_from([0.0, -0.01, 0.2, math.nan]),
        ),
        min_size=1,
        max_size=40,
    ),
    cuts=st.lists(st.integers(0, 40), max_size=4),
    bad=st.lists(st.integers(0, 39), max_size=5),
    fs_hz=st.sampled_from([50.0, 100.0, 200.0, 333.0]),
    start_s=st.sampled_from([0.0, 10.0, 1.7e9]),  # 1.7e9: a CAN log in Unix time
)
def test_chunk_invariance_property(steps, cuts, bad, fs_hz, start_s):
    t = start_s + np.cumsum(np.nan_to_num(steps, nan=0.0))
    t[np.isnan(steps)] = np.nan
    values = ride(np.nan_to_num(t))
    for i in bad:
        if i < len(t):
            values["speed_mps"][i] = -1.0
    splits = sorted(c for c in cuts if c <= len(t))
    assert_same(resample(t, values, splits, fs_hz=fs_hz), resample(t, values, fs_hz=fs_hz))


# --- CSV --------------------------------------------------------------------------


def write_text(path: Path, header: str, rows: np.ndarray) -> Path:
    lines = [header, *(",".join(repr(float(x)) for x in row) for row in rows)]
    path.write_text("\n".join(lines) + "\n")
    return path


def csv_rows(t: np.ndarray, values: dict[str, np.ndarray], names=CANONICAL) -> np.ndarray:
    return np.column_stack([t, *(values[q] for q in names)])


def test_round_trip_write_read(tmp_path):
    n = 300
    t = 0.25 + np.arange(n) / 100.0
    values = ride(t)
    values["susp_rear_m"][[10, 11, 200]] = np.nan
    extra = {
        "lat_deg": 48.1 + 1e-6 * np.arange(n),
        "lon_deg": np.full(n, 11.5),
        "fz_rear_n": 1800.0 + np.arange(n),
    }
    signals = UniformSignals(
        100.0,
        0.25,
        speed_mps=values["speed_mps"],
        susp_front_m=values["susp_front_m"],
        susp_rear_m=values["susp_rear_m"],
        lean_rad=values["lean_rad"],
        extra=extra,
    )
    path = tmp_path / "ride.csv"
    write_decoded_csv(path, signals)
    assert path.read_text().splitlines()[0] == HEADER + ",lat_deg,lon_deg,fz_rear_n"
    back = read_decoded_csv(path, fs_hz=100.0)
    assert back.rejections == {"susp_rear_m/not_finite": 3}
    assert_same(back, dataclasses.replace(signals, rejections=back.rejections))
    assert back.has_motion


def test_csv_irregular_times_and_ignored_columns(tmp_path):
    t = np.array([0.0, 0.004, 0.011, 0.02])
    v = {q: 0.01 + 0.5 * t for q in CANONICAL}
    rows = np.column_stack([csv_rows(t, v), np.arange(4.0)])
    path = write_text(tmp_path / "a.csv", HEADER + ",ax_mps2", rows)
    out = read_decoded_csv(path, fs_hz=200.0)
    np.testing.assert_allclose(out.speed_mps, 0.01 + 0.5 * np.arange(5) / 200.0, rtol=1e-12)
    assert out.extra == {}


def test_csv_gps_empty_cells_mean_no_fix(tmp_path):
    t = np.arange(0, 3.0, 0.01)
    v = ride(t)
    lat = np.where(np.arange(t.size) % 100 == 0, 48.0 + 1e-5 * t, np.nan)
    rows = np.column_stack([csv_rows(t, v), lat, np.where(np.isnan(lat), np.nan, 11.0)])
    path = write_text(tmp_path / "g.csv", HEADER + ",lat_deg,lon_deg", rows)
    text = path.read_text().replace("nan", "")
    path.write_text(text)
    out = read_decoded_csv(path, fs_hz=100.0)
    assert out.rejections == {}
    # fixes 1 s apart, within the 2 s GPS gap: interpolated between fixes
    np.testing.assert_allclose(out.extra["lat_deg"][:201], 48.0 + 1e-5 * out.t_s[:201], rtol=1e-12)
    assert np.isnan(out.extra["lat_deg"][201:]).all()  # after the last fix


def test_csv_missing_columns_named_with_expected_header(tmp_path):
    path = tmp_path / "m.csv"
    path.write_text("t_s,speed_mps,susp_front_m\n0,1,0\n")
    with pytest.raises(SignalError) as err:
        read_decoded_csv(path)
    msg = str(err.value)
    assert "['susp_rear_m', 'lean_rad']" in msg
    assert HEADER in msg


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "empty"),
        (HEADER + "\n", "no data rows"),
        (HEADER + "\n0,10,0.01,0.01,x\n", "'x' is not a number"),
    ],
)
def test_csv_unreadable(tmp_path, text, match):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(InputError, match=match):
        read_decoded_csv(path)


def test_csv_fewer_than_two_valid_samples(tmp_path):
    path = tmp_path / "one.csv"
    path.write_text(HEADER + "\n0,10,0.01,0.01,0.1\n")
    with pytest.raises(SignalError, match="speed_mps has 1 valid sample"):
        read_decoded_csv(path)
    path.write_text(HEADER + "\n0,10,0.01,0.01,nan\n0.01,10,0.01,0.01,2\n0.02,10,0,0,nan\n")
    with pytest.raises(SignalError, match=r"lean_rad has 0 valid sample.*out_of_range"):
        read_decoded_csv(path)


def test_csv_ride_that_never_moves_is_returned(tmp_path):
    t = np.arange(200) / 100.0
    v = ride(t)
    v["speed_mps"] = np.full(t.size, 1.0)
    out = read_decoded_csv(write_text(tmp_path / "still.csv", HEADER, csv_rows(t, v)))
    assert out.n_samples == 399  # 0 .. 1.99 s at 200 Hz
    assert not out.has_motion


def test_csv_bad_samples_counted(tmp_path):
    t, values = messy_input()
    out = read_decoded_csv(write_text(tmp_path / "messy.csv", HEADER, csv_rows(t, values)))
    assert_same(out, resample(t, values))
    assert out.rejections["speed_mps/out_of_range"] == 1
    assert out.rejections["lean_rad/time_not_increasing"] == 2


# --- units ------------------------------------------------------------------------


def test_millimetres_detected(tmp_path):
    t = np.arange(0, 20.0, 0.01)
    v = ride(t)
    v["susp_front_m"] = (v["susp_front_m"] - 0.04) * 1000.0  # static-referenced, in mm
    path = write_text(tmp_path / "mm.csv", HEADER, csv_rows(t, v))
    with pytest.raises(SignalError, match=r"susp_front_m looks like millimetres.*divide by 1000"):
        read_decoded_csv(path)
    v = ride(t)
    v["susp_rear_m"] = np.full(t.size, 35.0)  # at rest on its sag, top-out reference, mm
    v["speed_mps"] = np.zeros(t.size)
    with pytest.raises(SignalError, match="susp_rear_m looks like millimetres"):
        check_units(t, v)
    check_units(t, ride(t))  # metres pass


def test_degrees_detected():
    t = np.arange(0, 20.0, 0.01)
    v = ride(t)
    v["lean_rad"] = np.degrees(v["lean_rad"])
    with pytest.raises(SignalError, match=r"lean_rad looks like degrees.*pi/180"):
        check_units(t, v)
    # a bike lying on its side (1.5 rad) is rejected sample by sample, not "degrees"
    v["lean_rad"] = np.full(t.size, 1.5)
    check_units(t, v)
    # a few glitches above 1.6 rad are not enough (< 1 % of samples)
    v = ride(t)
    v["lean_rad"][:15] = 3.0
    check_units(t, v)


def test_kmh_detected_with_gps():
    t = np.arange(0, 60.0, 0.01)
    v = ride(t)
    v["speed_mps"] = np.full(t.size, 15.0)
    fix = np.arange(t.size) % 100 == 0
    # due north at 15 m/s: 15 m per second of latitude arc (R = 6371008.8 m)
    lat = np.where(fix, 48.0 + np.degrees(15.0 * t / 6_371_008.8), np.nan)
    lon = np.where(fix, 11.0, np.nan)
    check_units(t, {**v, "lat_deg": lat, "lon_deg": lon})
    v["speed_mps"] = v["speed_mps"] * 3.6
    with pytest.raises(SignalError, match=r"speed_mps looks like km/h.*x3\.60.*divide by 3\.6"):
        check_units(t, {**v, "lat_deg": lat, "lon_deg": lon})
    check_units(t, v)  # without GPS km/h cannot be told (documented)


def test_optional_names_match_design():
    # docs/architecture.md §4.2 "Decoded-signal CSV"
    assert OPTIONAL == ("lat_deg", "lon_deg", "fx_front_n", "fz_front_n", "fx_rear_n", "fz_rear_n")

"""Tests of onboard.curves: curvature from banking, the curve detector, chunk invariance."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from onboard.curves import (
    G_MPS2,
    Curve,
    CurveChunk,
    CurveDetector,
    CurveDetectorConfig,
    curvature_1pm,
    detect_curves,
    ideal_roll_angle_rad,
    roll_angle_rad,
)
from onboard.errors import ConfigError, InputError, SignalError

DEG = math.pi / 180.0


# -- a plain per-sample reference of the definition in the module docstring ---------


def reference(speed, lean, fs, cfg, t0=0.0):
    """Curves and per-second means by a straightforward loop (no streaming)."""
    c = curvature_1pm(speed, lean, cfg)
    n = len(c)
    valid = np.isfinite(c)
    min_samples = max(1, math.ceil(cfg.min_duration_s * fs - 1e-9))
    max_gap = math.floor(cfg.max_gap_s * fs + 1e-9)
    segments, cur = [], None  # cur = [start, last, side, strong]
    for i in range(n):
        if not valid[i]:
            continue
        a = abs(lean[i])
        side = 0 if a < cfg.exit_lean_rad else (1 if lean[i] > 0 else -1)
        if cur is not None and (side != cur[2] or i - cur[1] - 1 > max_gap):
            segments.append(cur)
            cur = None
        if side and cur is None:
            cur = [i, i, side, False]
        elif side:
            cur[1] = i
        if side and a >= cfg.enter_lean_rad:
            cur[3] = True
    if cur is not None:
        segments.append(cur)
    dist = np.where(np.isfinite(speed) & (speed > 0), speed, 0.0) / fs
    curves, in_curve = [], np.zeros(n, dtype=bool)
    for s, e, side, strong in segments:
        if not (strong and e - s + 1 >= min_samples):
            continue
        sl = slice(s, e + 1)
        ok = valid[sl]
        vv, cc = speed[sl][ok], np.abs(c[sl][ok])
        in_curve[sl] = True
        curves.append(
            Curve(
                start_t_s=t0 + s / fs,
                end_t_s=t0 + (e + 1) / fs,
                start_distance_m=math.fsum(dist[:s]),
                length_m=math.fsum(dist[sl]),
                mean_curvature_1pm=math.fsum(cc * vv) / math.fsum(vv),
                max_curvature_1pm=float(cc.max()),
                direction="right" if side > 0 else "left",
                mean_speed_mps=math.fsum(vv) / len(vv),
                max_lean_rad=float(np.abs(lean[sl][ok]).max()),
            )
        )
    per_second = []
    for k in range(n // fs):
        sl = slice(k * fs, (k + 1) * fs)
        m = in_curve[sl] & valid[sl]
        per_second.append(math.fsum(np.abs(c[sl][m])) / m.sum() if m.any() else math.nan)
    return curves, np.asarray(per_second)


def run_chunks(speed, lean, fs, cfg, cuts, t0=0.0):
    """Push the signal in pieces split at ``cuts``; concatenate everything returned."""
    det = CurveDetector(fs, t0, cfg)
    edges = [0, *cuts, len(speed)]
    outs = [det.push(speed[a:b], lean[a:b]) for a, b in itertools.pairwise(edges)]
    outs.append(det.finish())
    return (
        [c for o in outs for c in o.curves],
        np.concatenate([o.second_index for o in outs]),
        np.concatenate([o.mean_abs_curvature_1pm for o in outs]),
    )


def assert_same_curves(got, want, rtol):
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):
        assert g.direction == w.direction
        for name in (
            "start_t_s",
            "end_t_s",
            "start_distance_m",
            "length_m",
            "mean_curvature_1pm",
            "max_curvature_1pm",
            "mean_speed_mps",
            "max_lean_rad",
        ):
            assert getattr(g, name) == pytest.approx(getattr(w, name), rel=rtol, abs=1e-12), name


def feature_signal():
    """12.5 s at 10 Hz exercising every rule (cfg: 1 s minimum, 0.3 s max gap)."""
    fs = 10
    n = 125
    speed = np.full(n, 12.0) + 0.1 * np.arange(n) % 3
    lean = np.zeros(n)
    lean[5:22] = 14 * DEG  # right curve, 1.7 s
    lean[12:14] = np.nan  # short gap bridged inside it
    lean[22:35] = -13 * DEG  # S-bend: side change with no sample below the exit threshold
    lean[40:44] = 15 * DEG  # overtaking: 0.4 s, not a curve
    lean[50:70] = 8 * DEG  # between exit and enter: never a curve on its own
    lean[58] = 11 * DEG  # ... but one sample past enter confirms it (2 s long)
    lean[75:80] = 12 * DEG
    speed[80:85] = np.nan  # gap of 0.5 s > max gap: ends the curve before it is long enough
    lean[85:100] = 12 * DEG
    speed[92] = 1.0  # standstill-slow sample: a bridged gap
    lean[105:125] = -20 * DEG  # open at the end; the last half second is partial
    return speed, lean, fs, CurveDetectorConfig(min_duration_s=1.0, max_gap_s=0.3)


# -- curvature from banking ---------------------------------------------------------------


def test_curvature_by_hand():
    # 45 deg at 5 m/s: c = g tan(45)/v^2 = 9.80665 / 25 = 0.392266 1/m (exact to rounding)
    # 30 deg at 10 m/s: c = 9.80665 * (1/sqrt 3) / 100 = 0.05661872... 1/m
    c = curvature_1pm(np.array([5.0, 10.0, 10.0]), np.array([45 * DEG, 30 * DEG, -30 * DEG]))
    assert c[0] == pytest.approx(0.392266, rel=1e-12)
    assert c[1] == pytest.approx(9.80665 / math.sqrt(3) / 100, rel=1e-12)
    assert c[1] == pytest.approx(0.0566187, rel=1e-6)
    assert c[2] == -c[1]  # positive = right; left turns are negative


def test_curvature_nan_rules():
    cfg = CurveDetectorConfig()
    c = curvature_1pm(
        np.array([2.4, 2.5, np.nan, 10.0, 10.0, 10.0]),
        np.array([0.2, 0.2, 0.2, np.nan, math.pi / 2, -0.0]),
        cfg,
    )
    assert math.isnan(c[0])  # below min_speed_mps = 2.5
    assert c[1] == pytest.approx(G_MPS2 * math.tan(0.2) / 2.5**2, rel=1e-12)
    assert np.isnan(c[2:5]).all()
    assert c[5] == 0.0


def test_ideal_roll_angle_inverts_cossalter_relation():
    # phi = phi_i + arcsin(t sin(phi_i) / (h - t)) (Cossalter, steady turning): invert it.
    t, h = 0.07, 0.60
    phi_i = np.linspace(-1.5, 1.5, 3001)
    phi = phi_i + np.arcsin(t * np.sin(phi_i) / (h - t))
    np.testing.assert_allclose(ideal_roll_angle_rad(phi, t, h), phi_i, rtol=0, atol=1e-14)
    assert np.all(np.abs(phi) >= np.abs(phi_i))  # a wide tyre needs more lean
    np.testing.assert_array_equal(ideal_roll_angle_rad(phi, 0.0, h), phi)


def test_roll_angle_is_the_forward_relation_the_detector_inverts():
    # replay's cornering model leans the bike by roll_angle_rad; the detector's
    # ideal_roll_angle_rad must give the ideal angle back (Cossalter, steady turning).
    t, h = 0.07, 0.65
    phi_i = np.linspace(-1.2, 1.2, 241)
    phi = roll_angle_rad(phi_i, t, h)
    np.testing.assert_allclose(phi, phi_i + np.arcsin(t * np.sin(phi_i) / (h - t)), rtol=0,
                               atol=1e-15)
    np.testing.assert_allclose(ideal_roll_angle_rad(phi, t, h), phi_i, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(roll_angle_rad(phi_i, 0.0, h), phi_i)


def test_steady_circle_known_radius_and_speed():
    # R = 50 m at v = 15 m/s: tan(phi) = v^2 / (g R); 20 s in the circle at 200 Hz.
    fs, r_m, v = 200, 50.0, 15.0
    phi = math.atan(v * v / (G_MPS2 * r_m))
    n = 26 * fs
    lean = np.zeros(n)
    lean[2 * fs : 22 * fs] = phi
    speed = np.full(n, v)
    out = detect_curves(speed, lean, fs)
    assert len(out.curves) == 1
    c = out.curves[0]
    assert c.direction == "right"
    assert (c.start_t_s, c.end_t_s) == (2.0, 22.0)
    assert c.start_distance_m == pytest.approx(2 * v, rel=1e-12)
    assert c.length_m == pytest.approx(20 * v, rel=1e-12)
    assert c.mean_curvature_1pm == pytest.approx(1 / r_m, rel=1e-12)
    assert c.max_curvature_1pm == pytest.approx(1 / r_m, rel=1e-12)
    assert c.mean_speed_mps == pytest.approx(v, rel=1e-12)
    assert c.max_lean_rad == pytest.approx(phi, rel=1e-15)
    np.testing.assert_array_equal(out.second_index, np.arange(26))
    np.testing.assert_allclose(out.mean_abs_curvature_1pm[2:22], 1 / r_m, rtol=1e-12)
    assert np.isnan(out.mean_abs_curvature_1pm[:2]).all()
    assert np.isnan(out.mean_abs_curvature_1pm[22:]).all()
    left = detect_curves(speed, -lean, fs)
    assert left.curves[0].direction == "left"
    assert left.curves[0].mean_curvature_1pm == c.mean_curvature_1pm


def test_tyre_width_correction_recovers_the_radius():
    # Measured lean of a wide tyre (t = 0.07 m, h = 0.6 m) on R = 40 m at 20 m/s.
    fs, r_m, v, t, h = 100, 40.0, 20.0, 0.07, 0.6
    phi_i = math.atan(v * v / (G_MPS2 * r_m))
    phi = phi_i + math.asin(t * math.sin(phi_i) / (h - t))
    lean = np.zeros(10 * fs)
    lean[fs : 9 * fs] = phi
    speed = np.full(lean.size, v)
    cfg = CurveDetectorConfig(tyre_crown_radius_m=t, cog_height_m=h)
    corrected = detect_curves(speed, lean, fs, config=cfg).curves[0]
    assert corrected.mean_curvature_1pm == pytest.approx(1 / r_m, rel=1e-12)
    plain = detect_curves(speed, lean, fs).curves[0]
    assert plain.mean_curvature_1pm == pytest.approx(G_MPS2 * math.tan(phi) / v**2, rel=1e-12)
    assert plain.mean_curvature_1pm > 1.05 / r_m  # uncorrected overestimates by > 5 % here


# -- detector rules -------------------------------------------------------------------------


def test_overtaking_is_not_a_curve():
    fs = 200
    speed = np.full(10 * fs, 25.0)
    lean = np.zeros(10 * fs)
    lean[3 * fs : 4 * fs] = 15 * DEG  # 1 s lane change: shorter than min_duration_s = 2 s
    out = detect_curves(speed, lean, fs)
    assert out.curves == ()
    assert np.isnan(out.mean_abs_curvature_1pm).all()
    lean[3 * fs : int(5.5 * fs)] = 15 * DEG  # 2.5 s: a curve
    assert len(detect_curves(speed, lean, fs).curves) == 1


def test_parking_speed_is_not_a_curve():
    fs = 50
    speed = np.full(10 * fs, 1.5)  # manoeuvring below 2.5 m/s
    lean = np.full(10 * fs, 25 * DEG)
    assert detect_curves(speed, lean, fs).curves == ()


def test_hysteresis():
    fs = 100
    speed = np.full(20 * fs, 15.0)
    # Between the exit (6 deg) and enter (10 deg) thresholds for 10 s: never a curve.
    lean = np.zeros(20 * fs)
    lean[2 * fs : 12 * fs] = 8 * DEG
    assert detect_curves(speed, lean, fs).curves == ()
    # 12 -> 8 -> 12 deg stays in one curve: 8 deg is above the exit threshold.
    lean[2 * fs : 5 * fs] = 12 * DEG
    lean[5 * fs : 8 * fs] = 8 * DEG
    lean[8 * fs : 11 * fs] = 12 * DEG
    (one,) = detect_curves(speed, lean, fs).curves
    assert (one.start_t_s, one.end_t_s) == (2.0, 12.0)  # the 8 deg tail (11-12 s) belongs to it
    # Dipping to 5 deg (below exit) splits it in two.
    lean[5 * fs : 8 * fs] = 5 * DEG
    two = detect_curves(speed, lean, fs).curves
    assert [(c.start_t_s, c.end_t_s) for c in two] == [(2.0, 5.0), (8.0, 12.0)]


def test_extent_runs_from_exit_crossing_in_to_exit_crossing_out():
    fs = 100
    n = 12 * fs
    t = np.arange(n) / fs
    # Ramp 0 -> 20 deg over 2 s from t = 1, hold 3 s, ramp down over 2 s: a trapezoid.
    lean = np.interp(t, [0, 1, 3, 6, 8, 12], [0, 0, 20, 20, 0, 0]) * DEG
    (c,) = detect_curves(np.full(n, 12.0), lean, fs).curves
    first = np.flatnonzero(lean >= 6 * DEG)[0]
    last = np.flatnonzero(lean >= 6 * DEG)[-1]
    assert c.start_t_s == first / fs
    assert c.end_t_s == (last + 1) / fs
    assert c.start_t_s == pytest.approx(1.6, abs=1 / fs)  # 6/20 of the 2 s ramp
    assert c.end_t_s == pytest.approx(7.4, abs=1 / fs)


def test_s_bend_splits_at_the_side_change():
    fs = 100
    speed = np.full(10 * fs, 14.0)
    lean = np.zeros(10 * fs)
    lean[1 * fs : 4 * fs] = 12 * DEG
    lean[4 * fs : 7 * fs] = -12 * DEG  # flicked over between two samples, never below 6 deg
    a, b = detect_curves(speed, lean, fs).curves
    assert (a.direction, a.start_t_s, a.end_t_s) == ("right", 1.0, 4.0)
    assert (b.direction, b.start_t_s, b.end_t_s) == ("left", 4.0, 7.0)
    assert b.start_distance_m == pytest.approx(a.start_distance_m + a.length_m, rel=1e-12)
    # The same across a bridged NaN gap: still two curves.
    lean[4 * fs : 4 * fs + 20] = np.nan
    a, b = detect_curves(speed, lean, fs).curves
    assert (a.direction, a.end_t_s, b.direction, b.start_t_s) == ("right", 4.0, "left", 4.2)


def test_nan_gaps():
    fs = 100
    speed = np.full(12 * fs, 10.0)
    lean = np.zeros(12 * fs)
    lean[1 * fs : 9 * fs] = 15 * DEG
    # 0.3 s of missing speed (<= max_gap_s 0.5 s): bridged, one curve, no distance there.
    speed[4 * fs : 4 * fs + 30] = np.nan
    (c,) = detect_curves(speed, lean, fs).curves
    assert (c.start_t_s, c.end_t_s) == (1.0, 9.0)
    assert c.length_m == pytest.approx(10.0 * (8.0 - 0.3), rel=1e-12)
    # 1 s missing: ends the curve; the two halves (3 s, 4 s) are curves of their own.
    speed[4 * fs : 5 * fs] = np.nan
    a, b = detect_curves(speed, lean, fs).curves
    assert [(a.start_t_s, a.end_t_s), (b.start_t_s, b.end_t_s)] == [(1.0, 4.0), (5.0, 9.0)]
    # NaN samples never start or extend a curve.
    lean2 = np.zeros(12 * fs)
    lean2[2 * fs : 6 * fs] = 15 * DEG
    lean2[1 * fs : 2 * fs] = np.nan
    lean2[6 * fs : 6 * fs + 40] = np.nan
    (c,) = detect_curves(np.full(12 * fs, 10.0), lean2, fs).curves
    assert (c.start_t_s, c.end_t_s) == (2.0, 6.0)


def test_feature_signal_matches_reference():
    speed, lean, fs, cfg = feature_signal()
    curves, per_second = reference(speed, lean, fs, cfg)
    out = detect_curves(speed, lean, fs, config=cfg)
    assert_same_curves(out.curves, curves, rtol=1e-12)
    assert [(c.direction, c.start_t_s, c.end_t_s) for c in out.curves] == [
        ("right", 0.5, 2.2),
        ("left", 2.2, 3.5),
        ("right", 5.0, 7.0),
        ("right", 8.5, 10.0),
        ("left", 10.5, 12.5),
    ]
    np.testing.assert_array_equal(out.second_index, np.arange(12))
    np.testing.assert_allclose(out.mean_abs_curvature_1pm, per_second, rtol=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_random_signals_match_reference(seed):
    rng = np.random.default_rng(seed)
    fs, n = 20, 1200
    lean = np.cumsum(rng.normal(0, 1.5 * DEG, n))
    lean = np.clip(lean, -40 * DEG, 40 * DEG)
    speed = np.abs(12 + np.cumsum(rng.normal(0, 0.4, n)))
    for _ in range(8):  # NaN runs of random length, some bridged, some not
        i, k = rng.integers(0, n), rng.integers(1, 30)
        (lean if rng.random() < 0.5 else speed)[i : i + k] = np.nan
    cfg = CurveDetectorConfig(min_duration_s=1.0, max_gap_s=0.4)
    curves, per_second = reference(speed, lean, fs, cfg, t0=100.0)
    out = detect_curves(speed, lean, fs, t0_s=100.0, config=cfg)
    assert len(curves) > 3  # the signal exercises the detector
    assert_same_curves(out.curves, curves, rtol=1e-9)
    np.testing.assert_allclose(out.mean_abs_curvature_1pm, per_second, rtol=1e-9)
    # Random chunking gives exactly the same, bit for bit.
    cuts = np.sort(rng.choice(np.arange(1, n), size=40, replace=False)).tolist()
    got_c, got_k, got_v = run_chunks(speed, lean, fs, cfg, cuts, t0=100.0)
    assert got_c == list(out.curves)
    np.testing.assert_array_equal(got_k, out.second_index)
    np.testing.assert_array_equal(got_v, out.mean_abs_curvature_1pm)


# -- streaming ----------------------------------------------------------------------------


def test_chunk_invariance_at_every_split_point():
    speed, lean, fs, cfg = feature_signal()
    whole_c, whole_k, whole_v = run_chunks(speed, lean, fs, cfg, [])
    for cut in range(len(speed) + 1):
        got_c, got_k, got_v = run_chunks(speed, lean, fs, cfg, [cut])
        assert got_c == whole_c, cut
        np.testing.assert_array_equal(got_k, whole_k)
        np.testing.assert_array_equal(got_v, whole_v)
    # One sample at a time, and every pair of split points three samples apart.
    got = run_chunks(speed, lean, fs, cfg, list(range(1, len(speed))))
    assert got[0] == whole_c
    np.testing.assert_array_equal(got[2], whole_v)
    for cut in range(1, len(speed) - 3):
        got = run_chunks(speed, lean, fs, cfg, [cut, cut + 3])
        assert got[0] == whole_c
        np.testing.assert_array_equal(got[2], whole_v)


def test_seconds_released_once_in_order_and_with_bounded_delay():
    fs = 50
    speed = np.full(70 * fs, 20.0)
    lean = np.zeros(70 * fs)
    lean[5 * fs : 65 * fs] = 20 * DEG  # a 60 s curve
    det = CurveDetector(fs)
    released, curves = [], []
    for k in range(70):
        out = det.push(speed[k * fs : (k + 1) * fs], lean[k * fs : (k + 1) * fs])
        released.extend(out.second_index.tolist())
        curves.extend(out.curves)
        if k == 30:
            # confirmed after 2 s, so its seconds come out as they complete
            assert released == list(range(31))
            assert curves == []  # the curve itself is only reported when it ends
    out = det.finish()
    released.extend(out.second_index.tolist())
    assert released == list(range(70))
    assert len(curves) == 1


def test_candidate_holds_back_its_seconds_until_decided():
    fs = 10
    det = CurveDetector(fs, config=CurveDetectorConfig(min_duration_s=3.0))
    speed = np.full(fs, 10.0)
    lean = np.full(fs, 8 * DEG)  # in band, not yet a curve
    assert det.push(speed, np.zeros(fs)).second_index.tolist() == [0]
    for _ in range(4):
        assert det.push(speed, lean).second_index.size == 0
    out = det.push(speed, np.zeros(fs))  # below exit: rejected, everything is released
    assert out.second_index.tolist() == [1, 2, 3, 4, 5]
    assert np.isnan(out.mean_abs_curvature_1pm).all()


def test_finish_drops_partial_second_and_closes_open_curve():
    fs = 10
    speed = np.full(35, 10.0)
    lean = np.full(35, 15 * DEG)
    det = CurveDetector(fs, t0_s=5.0)
    first = det.push(speed, lean)
    assert first.curves == ()
    last = det.finish()
    assert len(last.curves) == 1
    assert (last.curves[0].start_t_s, last.curves[0].end_t_s) == (5.0, 8.5)
    assert first.second_index.tolist() + last.second_index.tolist() == [0, 1, 2]
    assert det.finish().curves == ()  # idempotent
    with pytest.raises(InputError, match="new CurveDetector"):
        det.push(speed, lean)


def test_empty_push_and_result_type():
    det = CurveDetector(10)
    out = det.push(np.zeros(0), np.zeros(0))
    assert isinstance(out, CurveChunk)
    assert out.curves == () and out.second_index.size == 0


# -- errors ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"exit_lean_rad": 0.3, "enter_lean_rad": 0.2}, "exit_lean_rad <= enter_lean_rad"),
        ({"exit_lean_rad": 0.0}, "0 < exit_lean_rad"),
        ({"enter_lean_rad": 2.0}, "pi/2"),
        ({"min_speed_mps": 0.0}, "min_speed_mps must be > 0"),
        ({"max_gap_s": -1.0}, "max_gap_s"),
        ({"tyre_crown_radius_m": 0.2, "cog_height_m": 0.3}, "cog_height_m >"),
        ({"tyre_crown_radius_m": -0.1}, ">= 0"),
        ({"min_duration_s": float("nan")}, "finite"),
    ],
)
def test_config_errors(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        CurveDetectorConfig(**kwargs)


def test_detector_input_errors():
    with pytest.raises(ConfigError, match="whole number"):
        CurveDetector(100.5)
    with pytest.raises(ConfigError, match="whole number"):
        CurveDetector(0)
    det = CurveDetector(100)
    with pytest.raises(SignalError, match="same length"):
        det.push(np.zeros(3), np.zeros(4))
    with pytest.raises(SignalError, match="numeric"):
        det.push(np.array(["a"]), np.array(["b"]))

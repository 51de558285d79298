"""Tests of :mod:`onboard.transfer`: road-to-suspension-travel transfer functions.

Reference throughout: the equations of motion of thesis Appendix B (Eq. B.1
with M, D, K of Eq. B.2-B.4 and the tyre forces of Eq. B.5, the rear one
delayed by tau = p / v), solved directly in the frequency domain,
``(-w^2 M + j w D + K) X = F``, and the output read as compression (positive
= wheel towards the body, docs/architecture.md §4.2), the negative of Eq. B.7/B.8:
front ``z_ft - z_s - a theta``, rear ``z_rr - z_s + b theta``, times the
sensor travel ratio.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from onboard.errors import ConfigError
from onboard.simulation.mismatch import mismatched_vehicles
from onboard.transfer import (
    damping_response,
    delay_free_response,
    half_vehicle_matrices,
    half_vehicle_ss,
    travel_response,
)
from onboard.vehicle import Vehicle, default_vehicle, mass_damping_stiffness

F_HZ = np.logspace(np.log10(0.05), 2.0, 120)
SPEEDS_MPS = (2.0, 5.0, 13.7, 30.0, 70.0)
# Direct solve and state space agree to ~5e-12 here; rtol 1e-9 leaves room
# for other BLAS builds. atol 1e-13 (m/m) only matters where front and
# delayed rear paths cancel and |H| passes near zero; the smallest |H| on
# these lines is ~1e-3 (at 0.05 Hz), so it does not hide an error.
RTOL, ATOL = 1e-9, 1e-13


def direct_solve(
    vehicle: Vehicle, f_hz: np.ndarray, rear_road: np.ndarray | complex
) -> tuple[np.ndarray, np.ndarray]:
    """Front and rear compression per unit front road input, by a direct complex solve.

    ``rear_road`` is the rear road input relative to the front one at each
    line: ``exp(-j w tau)`` for the wheelbase delay, 1 for pure heave, -1 for
    pure pitch, 0 for the front input alone.
    """
    m, d, k = mass_damping_stiffness(vehicle)
    w = 2.0 * np.pi * np.asarray(f_hz, dtype=np.float64)
    dyn = -(w**2)[:, None, None] * m + 1j * w[:, None, None] * d + k  # (n, 4, 4)
    force = np.zeros((w.size, 4), dtype=complex)
    force[:, 2] = vehicle.k_tyre_front_npm + 1j * w * vehicle.tyre_damping_nspm
    force[:, 3] = (vehicle.k_tyre_rear_npm + 1j * w * vehicle.tyre_damping_nspm) * rear_road
    x = np.linalg.solve(dyn, force[:, :, None])[:, :, 0]
    z_s, theta, z_ft, z_rr = x.T
    a, b = vehicle.cog_to_front_m, vehicle.cog_to_rear_m
    front = vehicle.front_travel_ratio * (z_ft - z_s - a * theta)
    rear = vehicle.rear_travel_ratio * (z_rr - z_s + b * theta)
    return front, rear


def delayed(vehicle: Vehicle, f_hz: np.ndarray, speed_mps: float) -> np.ndarray:
    return np.exp(-2j * np.pi * np.asarray(f_hz) * vehicle.wheelbase_m / speed_mps)


def undamped_modes(vehicle: Vehicle) -> tuple[np.ndarray, np.ndarray]:
    """Eigenfrequencies (Hz) and mode shapes of K x = w^2 M x, ascending."""
    m, _, k = mass_damping_stiffness(vehicle)
    w2, modes = scipy.linalg.eigh(k, m)
    return np.sqrt(w2) / (2.0 * np.pi), modes


def local_maxima(f_hz: np.ndarray, mag: np.ndarray) -> np.ndarray:
    inner = (mag[1:-1] > mag[:-2]) & (mag[1:-1] > mag[2:])
    return f_hz[1:-1][inner]


# --- equality with the equations of motion -----------------------------------------------


@pytest.mark.parametrize(
    "ratios", [(1.0, 1.0), (0.6, 1.7)], ids=["unit-ratios", "travel-ratios"]
)
def test_equals_direct_solve_of_the_equations_of_motion(ratios: tuple[float, float]) -> None:
    vehicle = default_vehicle().replace(front_travel_ratio=ratios[0],
                                        rear_travel_ratio=ratios[1])
    resp = travel_response(vehicle, F_HZ, np.array(SPEEDS_MPS))
    assert resp.front.shape == resp.rear.shape == (len(SPEEDS_MPS), F_HZ.size)
    for i, speed in enumerate(SPEEDS_MPS):
        front, rear = direct_solve(vehicle, F_HZ, delayed(vehicle, F_HZ, speed))
        np.testing.assert_allclose(resp.front[i], front, rtol=RTOL, atol=ATOL)
        np.testing.assert_allclose(resp.rear[i], rear, rtol=RTOL, atol=ATOL)
        single = travel_response(vehicle, F_HZ, speed)
        assert single.front.shape == (F_HZ.size,)
        np.testing.assert_array_equal(single.front, resp.front[i])


def test_travel_ratio_scales_the_output() -> None:
    base = default_vehicle()
    scaled = base.replace(front_travel_ratio=0.6, rear_travel_ratio=1.7)
    r0, r1 = travel_response(base, F_HZ, 20.0), travel_response(scaled, F_HZ, 20.0)
    np.testing.assert_allclose(r1.front, 0.6 * r0.front, rtol=1e-12)
    np.testing.assert_allclose(r1.rear, 1.7 * r0.rear, rtol=1e-12)


_PARAMETERS = ["sprung_mass_kg", "pitch_inertia_kgm2", "front_unsprung_mass_kg",
               "rear_unsprung_mass_kg", "cog_to_front_m", "cog_to_rear_m",
               "front_stiffness_npm", "rear_stiffness_npm", "front_damping_nspm",
               "rear_damping_nspm", "tyre_damping_nspm", "front_tyre_stiffness_npm",
               "rear_tyre_stiffness_npm"]


@settings(max_examples=60, deadline=None)
@given(
    factors=st.lists(st.floats(0.5, 1.5), min_size=len(_PARAMETERS),
                     max_size=len(_PARAMETERS)),
    ratios=st.tuples(st.floats(0.5, 2.0), st.floats(0.5, 2.0)),
    speed_mps=st.floats(2.0, 70.0),
)
def test_random_vehicles_equal_direct_solve(
    factors: list[float], ratios: tuple[float, float], speed_mps: float
) -> None:
    # Every parameter of the default vehicle within +-50 %.
    base = default_vehicle()
    changes: dict[str, float | str | None] = {
        k: getattr(base, k) * f for k, f in zip(_PARAMETERS, factors, strict=True)
    }
    vehicle = base.replace(**changes, front_travel_ratio=ratios[0],
                           rear_travel_ratio=ratios[1])
    f_hz = F_HZ[::4]
    resp = travel_response(vehicle, f_hz, speed_mps)
    front, rear = direct_solve(vehicle, f_hz, delayed(vehicle, f_hz, speed_mps))
    np.testing.assert_allclose(resp.front, front, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(resp.rear, rear, rtol=RTOL, atol=ATOL)


# --- the classifier's fast path -------------------------------------------------------

# Every vehicle the tests use: the default, with travel ratios, and the model
# mismatches of the accuracy goals (onboard.simulation.mismatch.mismatched_vehicles).
_VEHICLES = {"default": default_vehicle(),
             "travel-ratios": default_vehicle().replace(front_travel_ratio=0.6,
                                                        rear_travel_ratio=1.7),
             **mismatched_vehicles(default_vehicle())}
_GAIN_SPEEDS_MPS = np.array([2.5, 5.0, 10.0, 13.7, 20.0, 35.0, 60.0, 70.0])


def _gain_sum_reference(vehicle: Vehicle, f_hz: np.ndarray, speeds: np.ndarray) -> np.ndarray:
    resp = delay_free_response(vehicle, f_hz).at_speed(speeds)
    return np.abs(resp.front) ** 2 + np.abs(resp.rear) ** 2


@pytest.mark.parametrize("name", list(_VEHICLES))
def test_gain_sum_equals_the_complex_responses(name: str) -> None:
    # The classifier divides by gain_sum; it must be |H_front|^2 + |H_rear|^2
    # of at_speed (and of the direct solve) at every speed and line. An
    # imaginary cross term added instead of subtracted (the rear wheel
    # meeting the road before the front one) is off by -19 % to +23 %.
    vehicle = _VEHICLES[name]
    fast = delay_free_response(vehicle, F_HZ).gain_sum(_GAIN_SPEEDS_MPS)
    assert fast.shape == (_GAIN_SPEEDS_MPS.size, F_HZ.size)
    np.testing.assert_allclose(fast, _gain_sum_reference(vehicle, F_HZ, _GAIN_SPEEDS_MPS),
                               rtol=1e-12, atol=1e-24)
    for i, speed in enumerate(_GAIN_SPEEDS_MPS):
        front, rear = direct_solve(vehicle, F_HZ, delayed(vehicle, F_HZ, float(speed)))
        np.testing.assert_allclose(fast[i], np.abs(front) ** 2 + np.abs(rear) ** 2,
                                   rtol=1e-8, atol=1e-24)


@settings(max_examples=40, deadline=None)
@given(factors=st.lists(st.floats(0.5, 1.5), min_size=len(_PARAMETERS),
                        max_size=len(_PARAMETERS)),
       speeds=st.lists(st.floats(2.0, 70.0), min_size=1, max_size=4))
def test_gain_sum_equals_the_complex_responses_for_random_vehicles(
    factors: list[float], speeds: list[float]
) -> None:
    base = default_vehicle()
    vehicle = base.replace(**{k: getattr(base, k) * f
                              for k, f in zip(_PARAMETERS, factors, strict=True)})
    v = np.array(speeds)
    f_hz = F_HZ[::3]
    np.testing.assert_allclose(delay_free_response(vehicle, f_hz).gain_sum(v),
                               _gain_sum_reference(vehicle, f_hz, v), rtol=1e-12, atol=1e-24)


@pytest.mark.parametrize("name", list(_VEHICLES))
def test_damping_response_equals_the_model_with_that_damping(name: str) -> None:
    # The Woodbury update from the vehicle's own damping to any other must
    # equal the state space of a vehicle with that damping, scalar or per window.
    vehicle = _VEHICLES[name]
    resp = damping_response(vehicle, F_HZ)
    pairs = [(vehicle.front_damping_nspm, vehicle.rear_damping_nspm), (250.0, 3000.0),
             (2600.0, 400.0), (60.0, 60.0)]
    for cf, cr in pairs:
        ref = delay_free_response(vehicle.replace(front_damping_nspm=cf, rear_damping_nspm=cr),
                                  F_HZ)
        np.testing.assert_allclose(resp.at_damping(cf, cr).g, ref.g, rtol=1e-9, atol=1e-13)
    cf, cr = np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])
    per_window = resp.at_damping(cf, cr)
    assert per_window.g.shape == (2, 2, len(pairs), F_HZ.size)
    speeds = np.array([5.0, 13.7, 30.0, 60.0])
    gains = per_window.gain_sum(speeds)
    h = per_window.at_speed(speeds)
    np.testing.assert_allclose(gains, np.abs(h.front) ** 2 + np.abs(h.rear) ** 2, rtol=1e-12)
    for i, (a, b) in enumerate(pairs):
        ref = delay_free_response(vehicle.replace(front_damping_nspm=a, rear_damping_nspm=b),
                                  F_HZ)
        np.testing.assert_allclose(gains[i], ref.gain_sum(speeds[i : i + 1])[0], rtol=1e-8)


def test_damping_response_refuses_what_it_cannot_do() -> None:
    resp = damping_response(default_vehicle(), F_HZ)
    with pytest.raises(ConfigError, match="> 0"):
        resp.at_damping(0.0, 800.0)
    with pytest.raises(ConfigError, match="equal-length"):
        resp.at_damping(np.array([800.0, 900.0]), np.array([800.0]))


def test_delay_free_entries_are_one_input_at_a_time() -> None:
    vehicle = default_vehicle()
    g = delay_free_response(vehicle, F_HZ).g
    assert g.shape == (2, 2, F_HZ.size)
    front_only = direct_solve(vehicle, F_HZ, 0.0)
    np.testing.assert_allclose(g[0, 0], front_only[0], rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(g[1, 0], front_only[1], rtol=RTOL, atol=ATOL)
    # Rear input alone: the sum minus the front-only part (linearity).
    both = direct_solve(vehicle, F_HZ, 1.0)
    np.testing.assert_allclose(g[0, 1], both[0] - front_only[0], rtol=1e-8, atol=ATOL)
    np.testing.assert_allclose(g[1, 1], both[1] - front_only[1], rtol=1e-8, atol=ATOL)


def test_poles_are_the_roots_of_the_equations_of_motion() -> None:
    # det(s^2 M + s D + K) = 0, as the generalised eigenproblem of the
    # first-order companion form built from M, D, K directly.
    vehicle = default_vehicle()
    m, d, k = mass_damping_stiffness(vehicle)
    zero, eye = np.zeros((4, 4)), np.eye(4)
    lhs = np.block([[zero, eye], [-k, -d]])
    rhs = np.block([[eye, zero], [zero, m]])
    roots = scipy.linalg.eigvals(lhs, rhs)
    poles = half_vehicle_ss(vehicle).poles()

    def ordered(z: np.ndarray) -> np.ndarray:  # conjugates have equal real parts to ~1e-12
        return z[np.lexsort((z.imag, np.round(z.real, 6)))]

    np.testing.assert_allclose(ordered(poles), ordered(roots), rtol=1e-9)
    assert np.all(poles.real < 0.0)


def test_state_space_shapes_and_names() -> None:
    mats = half_vehicle_matrices(default_vehicle())
    assert mats.a.shape == (8, 8) and mats.b.shape == (8, 2) and mats.c.shape == (2, 8)
    sys = half_vehicle_ss(default_vehicle())
    assert sys.input_labels == ["zr_front", "zr_rear"]
    assert sys.output_labels == ["comp_front", "comp_rear"]
    assert np.all(sys.D == 0.0)


def test_frequency_response_equals_evalfr() -> None:
    sys = half_vehicle_ss(default_vehicle())
    f_hz = np.array([0.3, 1.7, 6.0, 13.5, 42.0])
    g = delay_free_response(default_vehicle(), f_hz).g
    for i, f in enumerate(f_hz):
        at = np.asarray(control.evalfr(sys, 2j * np.pi * f))
        np.testing.assert_allclose(g[:, :, i], at, rtol=1e-12, atol=1e-15)


# --- physics: low and high frequency, resonances, sign -----------------------------------


@pytest.mark.parametrize("speed_mps", [5.0, 30.0])
def test_static_limit_compression_vanishes(speed_mps: float) -> None:
    # A slow road lifts the whole bike without deflecting a spring: |H| -> 0.
    vehicle = default_vehicle()
    resp = travel_response(vehicle, np.array([1e-4, 1e-3, 1e-2]), speed_mps)
    for h in (resp.front, resp.rear):
        assert abs(h[0]) < 1e-6
        # Rigid following cancels the K and D terms exactly, leaving the
        # inertia -w^2 M x: |H| ~ w^2, a log-log slope of 2 (+-0.05).
        slopes = np.diff(np.log10(np.abs(h))) / np.diff(np.log10(resp.f_hz))
        np.testing.assert_allclose(slopes, 2.0, atol=0.05)
    g = delay_free_response(vehicle, np.array([1e-4])).g
    assert np.all(np.abs(g) < 1e-6)


def test_compression_sign_between_body_and_wheel_hop() -> None:
    # At 5 Hz the body hardly moves and the wheel follows the road: a road
    # rising under a wheel compresses that suspension (docs/architecture.md §4.2 sign).
    g = delay_free_response(default_vehicle(), np.array([5.0])).g[:, :, 0]
    assert g[0, 0].real > 0.5
    assert g[1, 1].real > 0.5


@pytest.mark.parametrize(("entry", "wheel_dof"), [((0, 0), 2), ((1, 1), 3)],
                         ids=["G_ff", "G_rr"])
def test_resonances_near_undamped_eigenfrequencies(
    entry: tuple[int, int], wheel_dof: int
) -> None:
    vehicle = default_vehicle()
    f_modes, shapes = undamped_modes(vehicle)
    body = f_modes[:2]
    # The wheel-hop mode of this wheel: the mode its unsprung mass dominates.
    m, _, _ = mass_damping_stiffness(vehicle)
    weight = np.abs(shapes) * np.sqrt(np.diag(m))[:, None]
    hop = f_modes[2 + int(np.argmax(weight[wheel_dof, 2:]))]
    f_hz = np.logspace(np.log10(0.3), np.log10(40.0), 4000)
    g = delay_free_response(vehicle, f_hz).g[entry]
    peaks = local_maxima(f_hz, np.abs(g))
    assert peaks.size == 2, peaks
    # 15 %: damping moves a compression peak away from the undamped
    # eigenfrequency (for base-excited travel with damping ratio 0.3 the peak
    # sits 1/sqrt(1 - 2 zeta^2) = 10 % above it; the wheel's coupling to the
    # body pulls the hop peak down by a similar amount).
    assert np.min(np.abs(peaks[0] / body - 1.0)) < 0.15, (peaks, body)
    assert abs(peaks[1] / hop - 1.0) < 0.15, (peaks, hop)


def test_roll_off_above_wheel_hop() -> None:
    vehicle = default_vehicle()
    f_modes, _ = undamped_modes(vehicle)
    f_hz = np.linspace(1.5 * f_modes[-1], 100.0, 400)
    g = delay_free_response(vehicle, f_hz).g
    g_50 = delay_free_response(vehicle, np.array([50.0])).g[:, :, 0]
    for entry in ((0, 0), (1, 1)):
        mag = np.abs(g[entry])
        assert np.all(np.diff(mag) < 0.0)
        # Above wheel hop the tyre force (k_T + j w d_T) Z drives the unsprung
        # mass alone: |H| ~ w^-2, easing towards w^-1 only above
        # k_T / (2 pi d_T) ~ 170 Hz. So the 50-100 Hz slope is between.
        slope = np.log10(mag[-1] / np.abs(g_50[entry])) / np.log10(100.0 / 50.0)
        assert -2.05 < slope < -1.5, slope
    # With the delay the envelope |G_ff| + |G_fr| bounds |H| and is small too.
    resp = travel_response(vehicle, f_hz, 20.0)
    peak = np.max(np.abs(travel_response(vehicle, np.linspace(5.0, 20.0, 300), 20.0).front))
    assert np.max(np.abs(resp.front[f_hz >= 50.0])) < 0.1 * peak


# --- the wheelbase delay -----------------------------------------------------------------


def test_delay_is_applied_to_the_rear_input() -> None:
    vehicle = default_vehicle()
    dfree = delay_free_response(vehicle, F_HZ)
    for speed in SPEEDS_MPS:
        phase = delayed(vehicle, F_HZ, speed)
        resp = dfree.at_speed(speed)
        np.testing.assert_allclose(resp.front, dfree.g[0, 0] + dfree.g[0, 1] * phase,
                                   rtol=1e-12)
        np.testing.assert_allclose(resp.rear, dfree.g[1, 0] + dfree.g[1, 1] * phase,
                                   rtol=1e-12)


@pytest.mark.parametrize("f_hz", [0.4, 1.7, 3.3, 9.0, 14.0, 55.0])
def test_response_is_periodic_in_the_delay_phase(f_hz: float) -> None:
    # At a fixed frequency H depends on the speed only through the phase
    # w p / v; adding one full turn (tau += 1/f) gives the same H.
    vehicle = default_vehicle()
    p = vehicle.wheelbase_m
    for speed in (3.0, 12.0, 40.0):
        slower = 1.0 / (1.0 / speed + 1.0 / (p * f_hz))
        a = travel_response(vehicle, np.array([f_hz]), speed)
        b = travel_response(vehicle, np.array([f_hz]), slower)
        np.testing.assert_allclose(b.front, a.front, rtol=1e-9)
        np.testing.assert_allclose(b.rear, a.rear, rtol=1e-9)
        assert not np.isclose(travel_response(vehicle, np.array([f_hz]), 1.1 * slower).front[0],
                              a.front[0], rtol=1e-3)


@pytest.mark.parametrize("speed_mps", [5.0, 20.0, 60.0])
def test_wheelbase_pattern_repeats_at_v_over_p(speed_mps: float) -> None:
    # At f = k v / p the rear wheel meets the road the front wheel met one
    # period earlier: the input is pure heave (both tyres in phase). Halfway
    # between, f = (k + 1/2) v / p, it is pure pitch (tyres in antiphase).
    vehicle = default_vehicle()
    period_hz = speed_mps / vehicle.wheelbase_m
    k = np.arange(1, int(60.0 / period_hz) + 1)
    heave_f, pitch_f = k * period_hz, (k + 0.5) * period_hz
    heave, pitch = travel_response(vehicle, heave_f, speed_mps), travel_response(
        vehicle, pitch_f, speed_mps)
    heave_ref = direct_solve(vehicle, heave_f, 1.0)
    pitch_ref = direct_solve(vehicle, pitch_f, -1.0)
    np.testing.assert_allclose(heave.front, heave_ref[0], rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(heave.rear, heave_ref[1], rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(pitch.front, pitch_ref[0], rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(pitch.rear, pitch_ref[1], rtol=RTOL, atol=ATOL)

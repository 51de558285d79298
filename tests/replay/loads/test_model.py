"""The reduced load model: kernels agree, statics, linear response, load transfer, energy."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from onboard.simulation.road import stationary_road
from onboard.vehicle import default_vehicle, mass_damping_stiffness
from replay.loads import KERNEL, DamperTable, LoadModel, LoadModelError, simulate_loads
from replay.loads.model import G_MPS2

VEHICLE = default_vehicle()


def _road(cls: str, length_m: float, seed: int = 1):
    r = stationary_road(cls, length_m, seed=seed)
    return np.arange(r.z_m.size) * r.ds_m, r.z_m


def test_compiled_kernel_is_built() -> None:
    # The package falls back to the Python twin without a compiler; here it must be built.
    assert KERNEL == "c"


def test_c_kernel_equals_python_reference() -> None:
    # Rough road (lift-off), a progressive damper table and braking: every branch.
    model = LoadModel(VEHICLE, DamperTable((-1.0, -0.1, 0.0, 0.1, 1.0),
                                           (-600.0, -120.0, 0.0, 200.0, 1500.0)),
                      DamperTable.linear(1000.0), contact_length_m=0.0)
    s, z = _road("F", 200.0)
    t, v = np.array([0.0, 3.0]), np.array([25.0, 15.0])
    a = simulate_loads(model, s, z, t, v, kernel="c")
    b = simulate_loads(model, s, z, t, v, kernel="python")
    assert a.lift_off_s[0] > 0  # the branch without tyre contact ran
    for name in ("fz_front_n", "fz_rear_n", "fs_front_n", "susp_rear_m"):
        np.testing.assert_allclose(a.columns[name], b.columns[name], rtol=1e-12, atol=1e-9)


def test_statics_on_a_flat_road() -> None:
    model = LoadModel.default(VEHICLE)
    s = np.array([0.0, 500.0])
    r = simulate_loads(model, s, np.zeros(2), np.array([0.0, 5.0]), np.array([20.0, 20.0]))
    front, rear = model.static_loads_n()
    np.testing.assert_allclose(r.columns["fz_front_n"], front, rtol=1e-12)
    np.testing.assert_allclose(r.columns["fz_rear_n"], rear, rtol=1e-12)
    assert front + rear == pytest.approx(VEHICLE.total_mass_kg * G_MPS2, rel=1e-12)
    # Static sag: the sprung weight share over the spring rate.
    assert r.columns["susp_front_m"][0] == pytest.approx(
        VEHICLE.sprung_mass_kg * G_MPS2 * VEHICLE.cog_to_rear_m / VEHICLE.wheelbase_m
        / VEHICLE.front_stiffness_npm, rel=1e-12)


@pytest.mark.parametrize("f_hz", [1.5, 3.0, 12.0])
def test_small_sine_road_matches_the_linear_frequency_response(f_hz: float) -> None:
    # 1 mm sine road, no lift-off, linear dampers, no footprint filter: the
    # front tyre force amplitude equals the linear model's (thesis Eq. B.1-B.5
    # solved directly) within 1 % (RK4 at 1 ms, a 0.4 % error at 12 Hz).
    speed, amp = 20.0, 1e-3
    lam = speed / f_hz
    s = np.arange(0.0, 20.0 * speed + 10.0, 0.01)
    z = amp * np.sin(2 * np.pi * s / lam)
    model = LoadModel.default(VEHICLE).__class__(VEHICLE, DamperTable.linear(
        VEHICLE.front_damping_nspm), DamperTable.linear(VEHICLE.rear_damping_nspm),
        contact_length_m=0.0)
    r = simulate_loads(model, s, z, np.array([0.0, 20.0]), np.array([speed, speed]))
    fz = r.columns["fz_front_n"][r.t_s > 12.0]
    measured = (fz.max() - fz.min()) / 2
    m, d, k = mass_damping_stiffness(VEHICLE)
    w = 2 * np.pi * f_hz
    tau = VEHICLE.wheelbase_m / speed
    kt_f = VEHICLE.k_tyre_front_npm + 1j * w * VEHICLE.tyre_damping_nspm
    kt_r = VEHICLE.k_tyre_rear_npm + 1j * w * VEHICLE.tyre_damping_nspm
    # Road phase at the front wheel (a wheelbase ahead of the rear) is e^{+j w tau}.
    zf, zr = amp * np.exp(1j * w * tau), amp
    x = np.linalg.solve(-w**2 * m + 1j * w * d + k, np.array([0, 0, kt_f * zf, kt_r * zr]))
    expected = abs(kt_f * (zf - x[2]))
    assert measured == pytest.approx(expected, rel=0.01)


def test_braking_transfers_load_to_the_front() -> None:
    # -5 m/s^2 from 30 m/s on a flat road: in steady state the front tyre
    # gains m_s a h / p (the sprung mass' inertia at the COG height).
    model = LoadModel.default(VEHICLE)
    s = np.array([0.0, 400.0])
    t = np.array([0.0, 2.0, 6.0])
    v = np.array([30.0, 30.0, 10.0])
    r = simulate_loads(model, s, np.zeros(2), t, v)
    front, _ = model.static_loads_n()
    steady = (r.t_s > 4.5) & (r.t_s < 5.5)
    gain = VEHICLE.sprung_mass_kg * 5.0 * VEHICLE.cog_height_m / VEHICLE.wheelbase_m
    np.testing.assert_allclose(r.columns["fz_front_n"][steady], front + gain, rtol=0.01)
    total = VEHICLE.total_mass_kg * -5.0
    np.testing.assert_allclose(r.columns["fx_front_n"][steady], 0.7 * total, rtol=1e-3)
    np.testing.assert_allclose(r.columns["fx_rear_n"][steady], 0.3 * total, rtol=1e-3)


def _energy_drift(step_s: float, duration_s: float = 10.0) -> tuple[float, float]:
    """Relative energy change of the undamped, unforced model after ``duration_s``."""
    from replay.loads import _halfcar  # type: ignore[attr-defined]

    v = VEHICLE
    p = LoadModel.default(v).parameters()
    p[10] = 0.0  # tyre damping
    n = round(duration_s / step_s)
    state = np.array([0.01, 0.005, -0.002, 0.003, 0.0, 0.0, 0.0, 0.0])
    start = state.copy()
    out = np.zeros((n + 1, 6))
    flat = np.array([-1.0, 1.0])
    _halfcar.run(p, np.zeros((2 * n + 1, 4)), np.zeros(2 * n + 1), np.ones(2 * n + 1), flat,
                 np.zeros(2), flat, np.zeros(2), state, step_s, out)

    def energy(x: np.ndarray) -> float:
        a, b = v.cog_to_front_m, v.cog_to_rear_m
        cf = x[2] - x[0] - a * x[1] + p[13]
        cr = x[3] - x[0] + b * x[1] + p[14]
        kinetic = 0.5 * (p[0] * x[4] ** 2 + p[1] * x[5] ** 2 + p[2] * x[6] ** 2
                         + p[3] * x[7] ** 2)
        springs = 0.5 * (p[6] * cf**2 + p[7] * cr**2 + p[8] * (p[15] - x[2]) ** 2
                         + p[9] * (p[16] - x[3]) ** 2)
        return kinetic + springs + G_MPS2 * (p[0] * x[0] + p[2] * x[2] + p[3] * x[3])

    swing = energy(start) - energy(np.zeros(8))  # the oscillating part
    return (energy(state) - energy(start)) / swing, float(n)


def test_energy_drift_is_rk4s_and_shrinks_with_the_step() -> None:
    # Undamped and unforced, the model conserves energy; classic RK4 damps a
    # mode of frequency w by about (h w)^6 / 72 of its energy per step. At
    # 1 ms over 10 s that is ~1e-4 for the 14 Hz wheel hop, and halving the
    # step must shrink the drift about 2^6 / 2 = 32 times (twice the steps).
    drift_1ms, n = _energy_drift(1e-3)
    drift_half, _ = _energy_drift(5e-4)
    m, _, k = mass_damping_stiffness(VEHICLE)
    w_max = float(np.sqrt(np.max(np.linalg.eigvals(np.linalg.solve(m, k)).real)))
    bound = n * (1e-3 * w_max) ** 6 / 72
    assert -bound <= drift_1ms < 0  # dissipative, never gains energy
    assert 20.0 < drift_1ms / drift_half < 45.0


def test_lift_off_never_pulls() -> None:
    s, z = _road("G", 400.0, seed=4)
    r = simulate_loads(LoadModel.default(VEHICLE), s, z, np.array([0.0, 10.0]),
                       np.array([30.0, 30.0]))
    assert np.all(r.columns["fz_front_n"] >= 0) and np.all(r.columns["fz_rear_n"] >= 0)
    assert r.lift_off_s[0] > 0 and np.any(r.columns["fz_front_n"] == 0)


def test_output_rate_and_lean() -> None:
    s = np.array([0.0, 300.0])
    c = np.array([0.01, 0.01])
    r = simulate_loads(LoadModel.default(VEHICLE), s, np.zeros(2), np.array([0.0, 4.0]),
                       np.array([15.0, 15.0]), curvature_1pm=c, out_fs_hz=200.0)
    assert r.fs_hz == 200.0 and np.allclose(np.diff(r.t_s), 0.005)
    np.testing.assert_allclose(r.columns["lean_rad"], np.arctan(15.0**2 * 0.01 / G_MPS2))


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"road_s_m": np.array([0.0, 10.0])}, "needs .* m of road"),
    ({"speed_mps": np.array([-1.0, 5.0])}, "speeds >= 0"),
    ({"road_z_m": np.array([0.0, np.nan])}, "finite"),
    ({"out_fs_hz": 300.0}, "divide the step rate"),
])
def test_bad_input(kwargs: dict, message: str) -> None:
    args = {"road_s_m": np.array([0.0, 1000.0]), "road_z_m": np.zeros(2),
            "t_s": np.array([0.0, 5.0]), "speed_mps": np.array([10.0, 10.0])}
    args.update(kwargs)
    with pytest.raises(LoadModelError, match=message):
        simulate_loads(LoadModel.default(VEHICLE), args.pop("road_s_m"), args.pop("road_z_m"),
                       args.pop("t_s"), args.pop("speed_mps"), **args)


def test_model_settings_are_checked() -> None:
    with pytest.raises(LoadModelError, match="brake_front_share"):
        LoadModel.default(VEHICLE).__class__(VEHICLE, DamperTable.linear(1.0),
                                              DamperTable.linear(1.0), brake_front_share=1.5)
    with pytest.raises(LoadModelError, match="increasing"):
        DamperTable((0.0, 0.0), (1.0, 2.0))


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), length_m=st.floats(3.0, 400.0),
       samples=st.integers(2, 80), fs_hz=st.sampled_from([5.0, 10.0, 50.0]))
def test_a_ride_cut_at_the_road_end_always_fits_its_road(seed: int, length_m: float,
                                                         samples: int, fs_hz: float) -> None:
    # Any speed profile (here random, long enough to leave the road) ended by
    # until_road_end: the ride never needs more road than there is, and it
    # ends within one integration step of the front wheel reaching the end.
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, length_m, max(2, round(length_m / 0.05)) + 1)
    t = np.arange(samples) / fs_hz
    v = rng.uniform(0.0, 60.0, samples)
    v[-1] = max(v[-1], 1.0)
    t = np.append(t, t[-1] + (length_m + 10.0) / v[-1])  # then on at v[-1]: past the road
    v = np.append(v, v[-1])
    model = LoadModel.default(VEHICLE)
    if length_m < VEHICLE.wheelbase_m + 60.0 * model.step_s:
        return
    r = simulate_loads(model, s, np.zeros(s.size), t, v, until_road_end=True)
    assert r.stopped_at_road_end
    front_end = r.columns["s_m"][-1] + VEHICLE.wheelbase_m
    assert front_end <= length_m + 1e-9
    assert front_end > length_m - 60.0 * model.step_s - 1e-9  # one step at most 60 m/s
    # A profile that stays on the road is ridden to its end, flag or not.
    short = simulate_loads(model, s, np.zeros(s.size), t[:2], v[:2], until_road_end=True)
    if not short.stopped_at_road_end:
        whole = simulate_loads(model, s, np.zeros(s.size), t[:2], v[:2])
        assert short.t_s[-1] == whole.t_s[-1]


def test_a_ride_past_the_road_end_is_refused_without_the_cut() -> None:
    s = np.array([0.0, 100.0])
    with pytest.raises(LoadModelError, match="until_road_end"):
        simulate_loads(LoadModel.default(VEHICLE), s, np.zeros(2), np.array([0.0, 10.0]),
                       np.array([20.0, 20.0]))

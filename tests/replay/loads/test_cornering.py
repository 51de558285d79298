"""The quasi-steady cornering model on top of the half-vehicle (replay.loads.cornering).

References: thesis Eq. 5.5 (a_lat = v^2 c); Cossalter, Motorcycle Dynamics (steady
turning: tan(phi) = v^2 c / g, the load factor 1 / cos(phi), the tyre-width
correction of the roll angle).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from onboard.curves import CurveDetectorConfig, curvature_1pm, roll_angle_rad
from onboard.simulation.road import stationary_road
from onboard.vehicle import default_vehicle
from replay.loads import DamperTable, LoadModel, simulate_loads
from replay.loads.cornering import cornering_state, project_road
from replay.loads.model import G_MPS2

VEHICLE = default_vehicle()
MODEL = LoadModel.default(VEHICLE)


def _steady(speed_mps: float, accel_g: float, model: LoadModel = MODEL, seconds: float = 3.0):
    c = accel_g * G_MPS2 / speed_mps**2
    s = np.array([0.0, speed_mps * seconds + 10.0])
    return simulate_loads(model, s, np.zeros(2), np.array([0.0, seconds]),
                          np.array([speed_mps, speed_mps]), curvature_1pm=np.array([c, c]),
                          out_fs_hz=200.0), c


@pytest.mark.parametrize(("speed_mps", "accel_g"), [(10.0, 1.0), (25.0, 0.5), (40.0, -0.8)])
def test_steady_curve_forces_follow_from_the_lean(speed_mps: float, accel_g: float) -> None:
    # In a steady turn on a flat road: the lateral forces add up to m a_y (Eq. 5.5),
    # each tyre's F_y / F_z = a_y / g, the vertical loads are the static ones, and the
    # suspension carries the load factor 1 / cos(phi) = sqrt(1 + (a_y/g)^2).
    r, c = _steady(speed_mps, accel_g)
    col = r.columns
    a_y = speed_mps**2 * c
    front, rear = MODEL.static_loads_n()
    np.testing.assert_allclose(col["fy_front_n"] + col["fy_rear_n"],
                               VEHICLE.total_mass_kg * a_y, rtol=1e-9)
    for end, static in (("front", front), ("rear", rear)):
        np.testing.assert_allclose(col[f"fz_{end}_n"], static, rtol=1e-9)
        np.testing.assert_allclose(col[f"fy_{end}_n"], col[f"fz_{end}_n"] * a_y / G_MPS2,
                                   rtol=1e-12)
    n = math.hypot(1.0, a_y / G_MPS2)
    straight = simulate_loads(MODEL, np.array([0.0, 200.0]), np.zeros(2),
                              np.array([0.0, 1.0]), np.array([speed_mps, speed_mps]),
                              out_fs_hz=200.0).columns
    np.testing.assert_allclose(col["fs_front_n"], n * straight["fs_front_n"][0], rtol=1e-9)
    np.testing.assert_allclose(col["lean_rad"], math.atan(a_y / G_MPS2), rtol=1e-12)
    assert np.sign(col["fy_front_n"][0]) == np.sign(accel_g)  # positive to the right


def test_a_straight_is_the_straight_line_model_bit_for_bit() -> None:
    r = stationary_road("C", 300.0, seed=2)
    s = np.arange(r.z_m.size) * r.ds_m
    t, v = np.array([0.0, 8.0]), np.array([22.0, 18.0])
    plain = simulate_loads(MODEL, s, r.z_m, t, v)
    zero = simulate_loads(MODEL, s, r.z_m, t, v, curvature_1pm=np.zeros(s.size))
    for name, x in plain.columns.items():
        np.testing.assert_array_equal(zero.columns[name], x, err_msg=name)
    assert not plain.columns["fy_front_n"].any() and not plain.columns["lean_rad"].any()


def test_c_kernel_equals_python_reference_in_a_curve() -> None:
    model = LoadModel(VEHICLE, DamperTable((-1.0, -0.1, 0.0, 0.1, 1.0),
                                           (-600.0, -120.0, 0.0, 200.0, 1500.0)),
                      DamperTable.linear(1000.0), contact_length_m=0.0)
    r = stationary_road("D", 120.0, seed=5)
    s = np.arange(r.z_m.size) * r.ds_m
    curv = np.interp(s, [0.0, 10.0, 30.0, 60.0, 80.0], [0.0, 0.0, 0.03, 0.03, 0.0])
    t, v = np.array([0.0, 3.0]), np.array([20.0, 16.0])
    a = simulate_loads(model, s, r.z_m, t, v, curvature_1pm=curv, kernel="c")
    b = simulate_loads(model, s, r.z_m, t, v, curvature_1pm=curv, kernel="python")
    assert a.columns["fy_front_n"].max() > 1000.0  # the curve was ridden
    for name in ("fz_front_n", "fy_rear_n", "fs_front_n", "susp_rear_m"):
        np.testing.assert_allclose(a.columns[name], b.columns[name], rtol=1e-12, atol=1e-9)


def test_roughness_keeps_acting_in_the_curve() -> None:
    # A 1 mm sine road at 12 Hz (linear dampers, point contact, no lift-off): the
    # model in the load plane feels the road stretched by 1/cos(phi), so the vertical
    # load fluctuates as much at 1 g as on the straight, and the lateral force as much
    # times a_y / g: the tyre needs the same friction share throughout.
    model = LoadModel(VEHICLE, DamperTable.linear(VEHICLE.front_damping_nspm),
                      DamperTable.linear(VEHICLE.rear_damping_nspm), contact_length_m=0.0)
    speed, f_hz, amp = 20.0, 12.0, 1e-3
    s = np.arange(0.0, 12.0 * speed + 10.0, 0.01)
    z = amp * np.sin(2 * np.pi * s * f_hz / speed)
    t, v = np.array([0.0, 12.0]), np.array([speed, speed])
    straight = simulate_loads(model, s, z, t, v)
    c = G_MPS2 / speed**2  # 1 g
    curve = simulate_loads(model, s, z, t, v, curvature_1pm=np.full(s.size, c))
    late = straight.t_s > 6.0

    def swing(x: np.ndarray) -> float:
        return float(x[late].max() - x[late].min()) / 2

    fz = swing(straight.columns["fz_front_n"])
    assert swing(curve.columns["fz_front_n"]) == pytest.approx(fz, rel=0.01)
    assert swing(curve.columns["fy_front_n"]) == pytest.approx(fz, rel=0.01)  # tan 45 = 1


def test_the_road_level_is_followed_not_projected() -> None:
    # Entering a 1 g curve on a road 5 cm above where the ride began (risen smoothly
    # over 50 m long before) loads the bike as on a level road: only roughness is
    # projected onto the load plane.
    speed = 15.0
    s = np.arange(0.0, 400.0, 0.05)
    rise = 0.05 * np.clip((s - 20.0) / 50.0, 0.0, 1.0) ** 2 * (3 - 2 * np.clip(
        (s - 20.0) / 50.0, 0.0, 1.0))
    c = G_MPS2 / speed**2
    curv = np.interp(s, [0.0, 150.0, 150.0 + speed, 400.0], [0.0, 0.0, c, c])
    t, v = np.array([0.0, 20.0]), np.array([speed, speed])
    level = simulate_loads(MODEL, s, np.zeros(s.size), t, v, curvature_1pm=curv)
    risen = simulate_loads(MODEL, s, rise, t, v, curvature_1pm=curv)
    in_curve = level.t_s > 10.0
    front = MODEL.static_loads_n()[0]
    gap = np.abs(risen.columns["fz_front_n"] - level.columns["fz_front_n"])[in_curve]
    assert gap.max() < 0.01 * front


def test_a_ride_that_starts_in_a_curve_starts_settled() -> None:
    r, _ = _steady(20.0, 1.0, seconds=1.0)
    fz = r.columns["fz_front_n"]
    assert fz.max() - fz.min() < 1e-6 * fz.mean()


def test_lean_with_the_tyre_width_reads_back_as_the_curvature() -> None:
    # Cossalter's tyre-width correction: the bike leans more than atan(v^2 c / g);
    # the onboard curve detector with the same vehicle inverts it.
    wide = VEHICLE.replace(tyre_crown_radius_m=0.07)
    model = dataclasses.replace(MODEL, vehicle=wide)
    r, c = _steady(18.0, 0.7, model=model, seconds=1.0)
    phi_i = math.atan(18.0**2 * c / G_MPS2)
    lean = r.columns["lean_rad"]
    np.testing.assert_allclose(lean, roll_angle_rad(phi_i, 0.07, wide.cog_height_m), rtol=1e-12)
    assert lean[0] > phi_i
    config = CurveDetectorConfig(tyre_crown_radius_m=0.07, cog_height_m=wide.cog_height_m)
    np.testing.assert_allclose(curvature_1pm(r.columns["speed_mps"], lean, config), c,
                               rtol=1e-9)


def test_cornering_state_and_projection_are_the_identity_on_a_straight() -> None:
    st = cornering_state(np.array([5.0, 20.0]), np.zeros(2))
    assert st.straight and np.all(st.load_factor == 1.0)
    z, dz = np.array([0.0, 1e-3, -2e-3]), np.array([0.1, -0.3, 0.2])
    pz, pdz = project_road(z, dz, np.ones(3), 5e-4)
    assert pz is z and pdz is dz
    st = cornering_state(np.array([10.0]), np.array([G_MPS2 / 100.0]))
    assert st.load_factor[0] == pytest.approx(math.sqrt(2.0), rel=1e-15)

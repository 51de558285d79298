"""Tests of :mod:`onboard.vehicle`: the Table B.1 parameter set, its TOML file, Eq. B.2-B.4.

References: thesis Appendix B (Eq. B.2 mass, B.3 damping, B.4 stiffness
matrix, Table B.1 parameters); docs/architecture.md §4.5 "Vehicle file" (keys, units).
"""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from onboard.errors import ConfigError
from onboard.vehicle import (
    Vehicle,
    default_vehicle,
    load_vehicle,
    mass_damping_stiffness,
    vehicle_from_dict,
)

DAMPER_FIELDS = ("damper_front", "damper_rear")
NUMERIC_FIELDS = [f.name for f in dataclasses.fields(Vehicle)
                  if f.name != "name" and f.name not in DAMPER_FIELDS]
REQUIRED_FIELDS = [f.name for f in dataclasses.fields(Vehicle)
                   if f.default is dataclasses.MISSING]
# docs/architecture.md §4.5 "Vehicle file": the required keys of the [vehicle] table.
DESIGN_REQUIRED_KEYS = [
    "name", "sprung_mass_kg", "pitch_inertia_kgm2", "front_unsprung_mass_kg",
    "rear_unsprung_mass_kg", "cog_to_front_m", "cog_to_rear_m", "front_stiffness_npm",
    "rear_stiffness_npm", "front_damping_nspm", "rear_damping_nspm", "tyre_stiffness_npm",
    "tyre_damping_nspm",
]


def _table(vehicle: Vehicle) -> dict[str, object]:
    return {k: v for k, v in dataclasses.asdict(vehicle).items()
            if v is not None and k not in DAMPER_FIELDS}


def _toml_lines(table: dict[str, object]) -> str:
    lines = ["[vehicle]"]
    for key, value in table.items():
        if isinstance(value, str):
            lines.append(f'{key} = "{value}"')
        elif isinstance(value, bool):
            lines.append(f"{key} = {str(value).lower()}")
        else:
            lines.append(f"{key} = {value!r}")
    return "\n".join(lines) + "\n"


def _write(tmp_path: Path, text: str, name: str = "vehicle.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# --- the file format ---------------------------------------------------------------------


def test_required_keys_are_those_of_design_md() -> None:
    assert REQUIRED_FIELDS == DESIGN_REQUIRED_KEYS


def test_default_vehicle_is_the_shipped_file() -> None:
    ref = resources.files("onboard").joinpath("data/default_vehicle.toml")
    with resources.as_file(ref) as path:
        assert load_vehicle(path) == default_vehicle()


def test_to_toml_round_trip(tmp_path: Path) -> None:
    vehicle = default_vehicle()
    loaded = load_vehicle(_write(tmp_path, vehicle.to_toml()))
    assert loaded == vehicle
    assert loaded.fingerprint() == vehicle.fingerprint()


def test_to_toml_round_trip_without_optional_tyres(tmp_path: Path) -> None:
    vehicle = default_vehicle().replace(front_tyre_stiffness_npm=None,
                                        rear_tyre_stiffness_npm=None, front_travel_ratio=0.62)
    text = vehicle.to_toml()
    assert "front_tyre_stiffness_npm" not in text
    assert load_vehicle(_write(tmp_path, text)) == vehicle


@pytest.mark.parametrize(
    "name",
    ["Ténéré 700", 'quote " and backslash \\', "tab\tnew line\n", "", "🏍 R 1250 GS"],
    ids=["latin", "quote", "control", "empty", "astral"],
)
def test_to_toml_round_trips_any_name(tmp_path: Path, name: str) -> None:
    # to_toml writes the name with json.dumps, whose \uXXXX escapes are valid
    # TOML for the basic plane; a character beyond it (an emoji) becomes a
    # surrogate pair, which TOML forbids.
    vehicle = default_vehicle().replace(name=name)
    assert load_vehicle(_write(tmp_path, vehicle.to_toml())) == vehicle


@settings(max_examples=60, deadline=None)
@given(
    factors=st.lists(st.floats(0.5, 1.5), min_size=len(NUMERIC_FIELDS),
                     max_size=len(NUMERIC_FIELDS)),
)
def test_to_toml_round_trip_of_any_parameters(factors: list[float]) -> None:
    base = default_vehicle().replace(tyre_crown_radius_m=0.07, cog_height_m=0.65)
    changes = {k: getattr(base, k) * f for k, f in zip(NUMERIC_FIELDS, factors, strict=True)}
    vehicle = base.replace(**changes)
    loaded = vehicle_from_dict(tomllib.loads(vehicle.to_toml())["vehicle"])
    # Floats are written with repr, so they come back bit for bit.
    assert loaded == vehicle
    assert loaded.fingerprint() == vehicle.fingerprint()


def test_integer_values_are_accepted(tmp_path: Path) -> None:
    table = _table(default_vehicle())
    table["sprung_mass_kg"] = 272
    vehicle = load_vehicle(_write(tmp_path, _toml_lines(table)))
    assert vehicle.sprung_mass_kg == 272.0


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("rear_stiffness_npm", -18500.0),
        ("front_travel_ratio", 0.0),
        ("tyre_damping_nspm", math.nan),
        ("pitch_inertia_kgm2", math.inf),
        ("cog_to_front_m", "0.808"),
        ("cog_to_rear_m", True),
        ("cog_height_m", -0.1),
    ],
    ids=["negative", "zero", "nan", "inf", "string", "bool", "negative-height"],
)
def test_bad_value_names_the_key(tmp_path: Path, key: str, value: object) -> None:
    table = _table(default_vehicle())
    table[key] = value
    path = _write(tmp_path, _toml_lines(table))  # repr gives TOML's nan and inf
    with pytest.raises(ConfigError, match=key) as info:
        load_vehicle(path)
    assert str(path) in str(info.value)


def test_name_must_be_a_string(tmp_path: Path) -> None:
    # docs/architecture.md §4.5: `name` is a string; a number slips through unvalidated today.
    table = _table(default_vehicle())
    table["name"] = 5
    with pytest.raises(ConfigError, match="name"):
        load_vehicle(_write(tmp_path, _toml_lines(table)))


def test_unknown_key_is_named(tmp_path: Path) -> None:
    table = _table(default_vehicle())
    table["spring_rate_npm"] = 1.0
    with pytest.raises(ConfigError, match="spring_rate_npm"):
        load_vehicle(_write(tmp_path, _toml_lines(table)))


@pytest.mark.parametrize("key", ["name", "sprung_mass_kg", "tyre_damping_nspm"])
def test_missing_key_is_named(tmp_path: Path, key: str) -> None:
    table = _table(default_vehicle())
    del table[key]
    with pytest.raises(ConfigError, match=rf"missing key.*{key}"):
        load_vehicle(_write(tmp_path, _toml_lines(table)))


def test_crown_radius_must_be_below_cog_height(tmp_path: Path) -> None:
    table = _table(default_vehicle())
    table.update(tyre_crown_radius_m=0.7, cog_height_m=0.65)
    with pytest.raises(ConfigError, match=r"cog_height_m.*tyre_crown_radius_m"):
        load_vehicle(_write(tmp_path, _toml_lines(table)))


@pytest.mark.parametrize(
    "text",
    ["[bike]\nname = 'x'\n", "vehicle = 5\n", ""],
    ids=["other-table", "not-a-table", "empty"],
)
def test_no_vehicle_table(tmp_path: Path, text: str) -> None:
    with pytest.raises(ConfigError, match=r"no \[vehicle\] table"):
        load_vehicle(_write(tmp_path, text))


def test_bad_toml(tmp_path: Path) -> None:
    path = _write(tmp_path, "[vehicle\nname = 'x'\n")
    with pytest.raises(ConfigError, match="not a valid TOML") as info:
        load_vehicle(path)
    assert str(path) in str(info.value)


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "latin1.toml"
    path.write_bytes(b"[vehicle]\nname = \"T\xe9n\xe9r\xe9\"\n")
    with pytest.raises(ConfigError, match="not a valid TOML"):
        load_vehicle(path)


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "nowhere.toml"
    with pytest.raises(ConfigError, match="no such vehicle file") as info:
        load_vehicle(path)
    assert str(path) in str(info.value)


def test_direct_construction_and_replace_validate() -> None:
    table = _table(default_vehicle())
    table["sprung_mass_kg"] = -1.0
    with pytest.raises(ConfigError, match="sprung_mass_kg"):
        Vehicle(**table)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="front_damping_nspm"):
        default_vehicle().replace(front_damping_nspm=0.0)
    with pytest.raises(ConfigError, match="no_such_parameter"):
        default_vehicle().replace(no_such_parameter=1.0)


# --- fingerprint -------------------------------------------------------------------------


def test_fingerprint_is_stable() -> None:
    vehicle = default_vehicle()
    fp = vehicle.fingerprint()
    assert len(fp) == 64 and int(fp, 16) >= 0  # sha256 hex
    assert default_vehicle().fingerprint() == fp
    # The same in another interpreter with another hash seed (no set/dict
    # iteration order may leak into it).
    code = "from onboard.vehicle import default_vehicle; print(default_vehicle().fingerprint())"
    env = dict(os.environ, PYTHONHASHSEED="12345")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, check=True)
    assert out.stdout.strip() == fp


def test_fingerprint_ignores_key_order(tmp_path: Path) -> None:
    table = _table(default_vehicle())
    reordered = dict(reversed(list(table.items())))
    loaded = load_vehicle(_write(tmp_path, _toml_lines(reordered)))
    assert loaded.fingerprint() == default_vehicle().fingerprint()


def test_fingerprint_ignores_integer_spelling(tmp_path: Path) -> None:
    # `272` and `272.0` in a vehicle file are the same vehicle (they compare
    # equal), so they must name the same model in a classified log.
    table = _table(default_vehicle())
    table["sprung_mass_kg"] = 272
    loaded = load_vehicle(_write(tmp_path, _toml_lines(table)))
    assert loaded == default_vehicle()
    assert loaded.fingerprint() == default_vehicle().fingerprint()


@pytest.mark.parametrize("key", NUMERIC_FIELDS)
def test_fingerprint_changes_with_each_parameter(key: str) -> None:
    base = default_vehicle().replace(tyre_crown_radius_m=0.07, cog_height_m=0.65)
    changed = base.replace(**{key: getattr(base, key) * 1.001})
    assert changed.fingerprint() != base.fingerprint()


def test_fingerprint_changes_with_name() -> None:
    vehicle = default_vehicle()
    assert vehicle.replace(name="other").fingerprint() != vehicle.fingerprint()


# --- derived quantities, Eq. B.2-B.4 -----------------------------------------------------


def test_derived_properties() -> None:
    v = default_vehicle()
    assert v.wheelbase_m == pytest.approx(0.808 + 0.717, rel=1e-15)
    assert v.k_tyre_front_npm == 160000.0
    assert v.k_tyre_rear_npm == 190000.0
    assert v.total_mass_kg == pytest.approx(272.0 + 22.0 + 30.0, rel=1e-15)
    shared = v.replace(front_tyre_stiffness_npm=None, rear_tyre_stiffness_npm=None)
    assert shared.k_tyre_front_npm == shared.k_tyre_rear_npm == v.tyre_stiffness_npm


def test_matrices_are_symmetric_positive_definite() -> None:
    m, d, k = mass_damping_stiffness(default_vehicle())
    for mat in (m, d, k):
        assert mat.shape == (4, 4)
        assert np.array_equal(mat, mat.T)
        # Positive definite (not only semi-definite): the tyres tie the model
        # to the ground, so no rigid-body motion is free of stiffness/damping.
        assert np.all(np.linalg.eigvalsh(mat) > 0.0)


def test_mass_matrix_is_eq_b2() -> None:
    m, _, _ = mass_damping_stiffness(default_vehicle())
    np.testing.assert_array_equal(m, np.diag([272.0, 55.0, 22.0, 30.0]))


def test_stiffness_matrix_is_eq_b4_by_hand() -> None:
    # thesis Eq. B.4 for the default vehicle, entries worked out by hand:
    # k_ft = 13000, k_rr = 18500 N/m, a = 0.808, b = 0.717 m, tyres 160000
    # front and 190000 N/m rear (Eq. B.4 has one k_T; the module allows two).
    #   k_ft a - k_rr b   = 10504 - 13264.5             = -2760.5
    #   k_ft a^2 + k_rr b^2 = 13000*0.652864 + 18500*0.514089 = 17997.8785
    expected = np.array([
        [31500.0, -2760.5, -13000.0, -18500.0],
        [-2760.5, 17997.8785, -10504.0, 13264.5],
        [-13000.0, -10504.0, 173000.0, 0.0],
        [-18500.0, 13264.5, 0.0, 208500.0],
    ])
    _, _, k = mass_damping_stiffness(default_vehicle())
    np.testing.assert_allclose(k, expected, rtol=1e-12, atol=1e-9)


def test_damping_matrix_is_eq_b3_by_hand() -> None:
    # thesis Eq. B.3 for the default vehicle: d_ft = 800, d_rr = 1000,
    # d_T = 150 N s/m; d_ft a - d_rr b = 646.4 - 717 = -70.6,
    # d_ft a^2 + d_rr b^2 = 522.2912 + 514.089 = 1036.3802.
    expected = np.array([
        [1800.0, -70.6, -800.0, -1000.0],
        [-70.6, 1036.3802, -646.4, 717.0],
        [-800.0, -646.4, 950.0, 0.0],
        [-1000.0, 717.0, 0.0, 1150.0],
    ])
    _, d, _ = mass_damping_stiffness(default_vehicle())
    np.testing.assert_allclose(d, expected, rtol=1e-12, atol=1e-9)


def test_single_tyre_stiffness_is_eq_b4_as_printed() -> None:
    v = default_vehicle().replace(front_tyre_stiffness_npm=None, rear_tyre_stiffness_npm=None)
    _, _, k = mass_damping_stiffness(v)
    assert k[2, 2] == v.front_stiffness_npm + v.tyre_stiffness_npm
    assert k[3, 3] == v.rear_stiffness_npm + v.tyre_stiffness_npm


@settings(max_examples=60, deadline=None)
@given(factors=st.lists(st.floats(0.5, 1.5), min_size=13, max_size=13))
def test_matrices_equal_the_element_energies(factors: list[float]) -> None:
    # Independent derivation: each spring/damper of Fig. B.1 contributes
    # c e e^T, with e the gradient of its elongation in x = (z_s, theta, z_ft,
    # z_rr): front suspension z_s + a theta - z_ft, rear z_s - b theta - z_rr,
    # front tyre z_ft (- z_R), rear tyre z_rr (- z_R delayed).
    base = default_vehicle()
    keys = ["sprung_mass_kg", "pitch_inertia_kgm2", "front_unsprung_mass_kg",
            "rear_unsprung_mass_kg", "cog_to_front_m", "cog_to_rear_m", "front_stiffness_npm",
            "rear_stiffness_npm", "front_damping_nspm", "rear_damping_nspm",
            "tyre_damping_nspm", "front_tyre_stiffness_npm", "rear_tyre_stiffness_npm"]
    v = base.replace(**{k: getattr(base, k) * f for k, f in zip(keys, factors, strict=True)})
    a, b = v.cog_to_front_m, v.cog_to_rear_m
    e_front = np.array([1.0, a, -1.0, 0.0])
    e_rear = np.array([1.0, -b, 0.0, -1.0])
    e_tf = np.array([0.0, 0.0, 1.0, 0.0])
    e_tr = np.array([0.0, 0.0, 0.0, 1.0])

    def assemble(cf: float, cr: float, ctf: float, ctr: float) -> np.ndarray:
        return (cf * np.outer(e_front, e_front) + cr * np.outer(e_rear, e_rear)
                + ctf * np.outer(e_tf, e_tf) + ctr * np.outer(e_tr, e_tr))

    m, d, k = mass_damping_stiffness(v)
    np.testing.assert_allclose(
        k, assemble(v.front_stiffness_npm, v.rear_stiffness_npm, v.k_tyre_front_npm,
                    v.k_tyre_rear_npm), rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(
        d, assemble(v.front_damping_nspm, v.rear_damping_nspm, v.tyre_damping_nspm,
                    v.tyre_damping_nspm), rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(
        np.diag(m), [v.sprung_mass_kg, v.pitch_inertia_kgm2, v.front_unsprung_mass_kg,
                     v.rear_unsprung_mass_kg])


# --- the default vehicle is a plausible large adventure bike -----------------------------


def test_default_vehicle_is_plausible() -> None:
    v = default_vehicle()
    # A 1250 cc adventure bike (~250 kg) with a 75 kg rider.
    assert 300.0 <= v.total_mass_kg <= 350.0
    assert 1.4 <= v.wheelbase_m <= 1.7
    assert v.front_travel_ratio == v.rear_travel_ratio == 1.0
    m, _, k = mass_damping_stiffness(v)
    # Undamped modes: generalised eigenproblem K x = w^2 M x.
    w2, modes = scipy.linalg.eigh(k, m)
    f_hz = np.sqrt(w2) / (2.0 * np.pi)
    body, hop = f_hz[:2], f_hz[2:]
    assert np.all((body > 1.0) & (body < 3.0)), f_hz
    assert np.all((hop > 10.0) & (hop < 20.0)), f_hz
    # The two high modes are wheel hop: each is dominated by one unsprung mass.
    for j in (2, 3):
        shape = np.abs(modes[:, j]) * np.sqrt(np.diag(m))  # mass-weighted participation
        assert int(np.argmax(shape)) in (2, 3)


# --- damper tables ([damper.front] / [damper.rear]) -------------------------------------

# An asymmetric, digressive pair reduced to wheel travel (compression positive).
FRONT_TABLE = "[damper.front]\nvelocity_mps = [-1.0, -0.1, 0.0, 0.1, 1.0]\n" \
              "force_n = [-900.0, -240.0, 0.0, 100.0, 420.0]\n"
REAR_TABLE = "[damper.rear]\nvelocity_mps = [-1.0, 0.0, 0.12, 1.0]\n" \
             "force_n = [-1100.0, 0.0, 150.0, 500.0]\n"
# The default vehicle's fingerprint as released (before damper tables existed):
# a file without tables must keep naming the same model.
DEFAULT_FINGERPRINT = "d505eb76a77c51537de0d3e232233d3ba6cc500dc08746adbff3a3bb46f08457"


def test_fingerprint_without_tables_is_the_released_one() -> None:
    assert default_vehicle().fingerprint() == DEFAULT_FINGERPRINT
    assert not default_vehicle().has_damper_tables


def test_damper_tables_are_read_and_round_trip(tmp_path: Path) -> None:
    text = default_vehicle().to_toml() + "\n" + FRONT_TABLE + "\n" + REAR_TABLE
    vehicle = load_vehicle(_write(tmp_path, text))
    assert vehicle.has_damper_tables
    assert vehicle.damper_front is not None and vehicle.damper_rear is not None
    assert vehicle.damper_front.velocity_mps == (-1.0, -0.1, 0.0, 0.1, 1.0)
    assert vehicle.damper_rear.force_n == (-1100.0, 0.0, 150.0, 500.0)
    again = load_vehicle(_write(tmp_path, vehicle.to_toml(), "again.toml"))
    assert again == vehicle and again.fingerprint() == vehicle.fingerprint()
    # The tables are part of the model: they change the fingerprint, and so
    # does each of their points.
    assert vehicle.fingerprint() != DEFAULT_FINGERPRINT
    other = load_vehicle(_write(tmp_path, text.replace("420.0", "421.0"), "other.toml"))
    assert other.fingerprint() != vehicle.fingerprint()


def test_one_table_only_and_the_linear_fallback(tmp_path: Path) -> None:
    vehicle = load_vehicle(_write(tmp_path, default_vehicle().to_toml() + REAR_TABLE))
    assert vehicle.damper_front is None and vehicle.has_damper_tables
    front = vehicle.damper_curve("front")
    np.testing.assert_allclose(front.force_at(np.array([-0.3, 0.2])),
                               [-0.3 * 800.0, 0.2 * 800.0], rtol=1e-15)
    assert vehicle.damper_curve("rear") is vehicle.damper_rear
    with pytest.raises(ConfigError, match="front' or 'rear"):
        vehicle.damper_curve("middle")


def test_replace_keeps_and_sets_tables(tmp_path: Path) -> None:
    vehicle = load_vehicle(_write(tmp_path, default_vehicle().to_toml() + FRONT_TABLE))
    heavier = vehicle.replace(sprung_mass_kg=300.0)
    assert heavier.damper_front == vehicle.damper_front
    assert heavier.replace(damper_front=None).fingerprint() == default_vehicle().replace(
        sprung_mass_kg=300.0).fingerprint()
    with pytest.raises(ConfigError, match="DamperCurve"):
        default_vehicle().replace(damper_front={"velocity_mps": [0, 1], "force_n": [0, 1]})


@pytest.mark.parametrize(("table", "message"), [
    ("[damper.front]\nvelocity_mps = [0.0, 1.0]\n", "missing \\['force_n'\\]"),
    ("[damper.front]\nvelocity_mps = [0.0, 1.0]\nforce_n = [0.0, 1.0]\nunit = 'N'\n",
     "unknown key\\(s\\) \\['unit'\\]"),
    ("[damper.middle]\nvelocity_mps = [0.0, 1.0]\nforce_n = [0.0, 1.0]\n",
     "unknown table\\(s\\) \\['middle'\\]"),
    ("[damper.front]\nvelocity_mps = [0.0]\nforce_n = [0.0]\n", "at least two"),
    ("[damper.front]\nvelocity_mps = [0.0, 1.0, 2.0]\nforce_n = [0.0, 1.0]\n", "equal length"),
    ("[damper.front]\nvelocity_mps = [1.0, 0.0]\nforce_n = [0.0, 1.0]\n", "strictly increasing"),
    ("[damper.front]\nvelocity_mps = [0.0, 1.0, 2.0]\nforce_n = [0.0, 500.0, 400.0]\n",
     "passive damper"),
    ("[damper.front]\nvelocity_mps = [0.0, 1.0]\nforce_n = [5.0, 5.0]\n", "passive damper"),
    ("[damper.front]\nvelocity_mps = [0.0, 1.0]\nforce_n = [0.0, nan]\n", "finite"),
    ("[damper.front]\nvelocity_mps = [0.0, true]\nforce_n = [0.0, 1.0]\n", "lists of numbers"),
    ("[damper.front]\nvelocity_mps = '0, 1'\nforce_n = [0.0, 1.0]\n", "lists of numbers"),
    ("damper = 3\n", "must hold tables"),
], ids=["missing", "unknown-key", "unknown-end", "one-point", "lengths", "order", "falling",
        "flat", "nan", "bool", "string", "not-a-table"])
def test_bad_damper_table_names_what_is_wrong(tmp_path: Path, table: str, message: str) -> None:
    text = (table + default_vehicle().to_toml()) if table.startswith("damper =") else (
        default_vehicle().to_toml() + table)
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError, match=message) as err:
        load_vehicle(path)
    assert str(path) in str(err.value)

"""Tests of the track exports: OpenCRG (read back by the OpenCRG C library through
pycrg, and by replay.crg), OpenDRIVE (structure, plan-view continuity, and the
ASAM quality checker when installed) and the speed CSV."""

from __future__ import annotations

import csv
import itertools
import math
import os
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

from replay.crg import read_crg
from replay.errors import OutputError
from replay.opencrg import write_crg
from replay.opendrive import write_opendrive
from replay.riders import BUILTIN_RIDERS
from replay.road import ClassLayout, RoadGenerator, RoadSettings, lateral_positions_m
from replay.speed import resample, speed_profile
from replay.speed_csv import SPEED_CSV_HEADER, write_speed_csv
from replay.trajectory import Trajectory, TrapezoidCurve

pycrg = pytest.importorskip("pycrg")

_CURVES = [TrapezoidCurve(50.0, 20.0, 40.0, 0.05), TrapezoidCurve(200.0, 30.0, 0.0, -0.03),
           TrapezoidCurve(300.0, 10.0, 200.0, 0.02)]  # total heading 6.3 rad: wraps past 2 pi


def _write(tmp_path: Path, block: int = 1000) -> tuple[Path, RoadGenerator, Trajectory]:
    traj = Trajectory(600.0, _CURVES)
    gen = RoadGenerator(ClassLayout(np.array([0.0, 250.0, 600.0]), np.array([2, 3])),
                        RoadSettings(), seed=3)
    path = write_crg(tmp_path / "road.crg", nu=gen.n_points, du_m=gen.ds_m,
                     v_m=lateral_positions_m(3.0, 3), heading_rad=traj.heading_on_grid_rad,
                     profile_m=gen.chunk, max_curvature_1pm=0.05, comment=["test track"],
                     block=block)
    return path, gen, traj


def test_crg_loads_in_the_c_library_and_equals_the_profile(tmp_path: Path) -> None:
    path, gen, traj = _write(tmp_path)
    data = pycrg.DataSet.open(path, check=True)  # OpenCRG's consistency check passes
    cp = data.create_contact_point()
    u = np.arange(gen.n_points) * gen.ds_m
    ref = gen.elevation_m().astype(np.float32).astype(np.float64)
    # Acceptance: z(u, 0) equals the profile to float32 precision.
    for v in (0.0, -1.5, 0.7):
        np.testing.assert_allclose(cp.uv_to_z_many(u, np.full_like(u, v)), ref, rtol=0,
                                   atol=1e-9)
    # Heading: at the middle of each segment the C library's heading is the
    # trajectory's, to float32 (the segment heading is constant along it).
    mid = u[:-1] + 0.5 * gen.ds_m
    phi, kappa = cp.uv_to_pk_many(mid, np.zeros_like(mid))
    err = np.angle(np.exp(1j * (phi - traj.heading_rad(mid))))
    assert np.max(np.abs(err)) < 1e-6
    # Curvature follows the trapezoid. The headings we store give it to 5e-6 1/m
    # (float32 headings over du = 5 cm; replay.crg differences them); the C
    # library's own evaluation is coarser: measured up to 1.3e-4 1/m off at
    # every fifth cross section even mid-spiral, 2.2e-4 1/m at the corners.
    np.testing.assert_allclose(kappa, traj.curvature_1pm(mid), rtol=0, atol=3e-4)
    stored = read_crg(path).curvature_1pm[1:-1]
    far = np.min(np.abs(u[1:-1, None] - traj.knots_m[None, :]), axis=1) > gen.ds_m
    np.testing.assert_allclose(stored[far], traj.curvature_1pm(u[1:-1][far]), rtol=0,
                               atol=1e-5)
    # The reference line: the C library's x/y and ours agree to float32 headings.
    x, y = cp.uv_to_xy_many(u, np.zeros_like(u))
    px, py = traj.position_m(u)
    assert np.max(np.hypot(x - px, y - py)) < 1e-4


def test_crg_blocks_and_onboard_reader(tmp_path: Path) -> None:
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    a, gen, _ = _write(tmp_path / "a", 997)
    b, _, _ = _write(tmp_path / "b", 10**6)
    road = read_crg(a)
    other = read_crg(b)
    # Blocks change the values only by rounding (1e-12 m before float32, so a
    # value next to a float32 rounding boundary may flip by one float32 step).
    np.testing.assert_allclose(road.z_m, other.z_m, rtol=1e-7, atol=1e-10)
    np.testing.assert_allclose(road.phi_rad, other.phi_rad, rtol=1e-7, atol=1e-12)
    assert road.modifiers == {}  # explicit empty $ROAD_CRG_MODS: no default modifiers
    assert road.data_format == "KRBI" and road.z_m.shape == (gen.n_points, 3)
    # The file holds the profile in float32 (as written in blocks of 997, compared
    # with the profile in one piece: the same rounding caveat as above).
    np.testing.assert_allclose(road.z_m[:, 1], gen.elevation_m(), rtol=6e-8, atol=1e-10)
    assert a.stat().st_size % 4 == 0


def test_crg_refuses_a_centre_of_curvature_on_the_road(tmp_path: Path) -> None:
    traj = Trajectory(100.0, [TrapezoidCurve(10.0, 0.0, 20.0, 0.5)])
    with pytest.raises(OutputError, match="narrower"):
        write_crg(tmp_path / "x.crg", nu=11, du_m=10.0, v_m=lateral_positions_m(4.0, 3),
                  heading_rad=traj.heading_on_grid_rad, profile_m=lambda a, n: np.zeros(n),
                  max_curvature_1pm=0.5)


def _f(el: ET.Element, key: str, default: str | None = None) -> float:
    """A numeric XML attribute (``default`` where it is missing)."""
    value = el.get(key, default)
    assert value is not None, f"{el.tag} has no {key}"
    return float(value)


def _geometry_end(g: ET.Element) -> tuple[float, float]:
    """End of an OpenDRIVE geometry from its own attributes, by adaptive quadrature."""
    x0, y0, hdg, length = (_f(g, k) for k in ("x", "y", "hdg", "length"))
    kind = g[0]
    if kind.tag == "line":
        k0 = k1 = 0.0
    elif kind.tag == "arc":
        k0 = k1 = _f(kind, "curvature")
    else:
        k0, k1 = _f(kind, "curvStart"), _f(kind, "curvEnd")

    def phi(t: float) -> float:
        return hdg + k0 * t + 0.5 * (k1 - k0) / length * t * t

    x = quad(lambda t: math.cos(phi(t)), 0, length, limit=500, epsabs=1e-12)[0]
    y = quad(lambda t: math.sin(phi(t)), 0, length, limit=500, epsabs=1e-12)[0]
    return x0 + x, y0 + y


def _xodr(tmp_path: Path) -> Path:
    traj = Trajectory(900.0, [*_CURVES, TrapezoidCurve(650.0, 40.0, 100.0, -0.04)])
    return write_opendrive(tmp_path / "road.xodr", traj, width_m=3.0, crg_file="road.crg",
                           crg_length_m=900.0)


def test_opendrive_plan_view_is_continuous(tmp_path: Path) -> None:
    root = ET.parse(_xodr(tmp_path)).getroot()
    header = root.find("header")
    assert header is not None and (header.get("revMajor"), header.get("revMinor")) == ("1", "7")
    road = root.find("road")
    assert road is not None
    geoms = road.findall("planView/geometry")
    assert {g[0].tag for g in geoms} == {"line", "spiral", "arc"}
    s = 0.0
    for prev, nxt in itertools.pairwise(geoms):
        assert _f(prev, "s") == pytest.approx(s)
        s += _f(prev, "length")
        # Each geometry starts where the previous one ends, within 1e-6 m.
        ex, ey = _geometry_end(prev)
        assert math.hypot(ex - _f(nxt, "x"), ey - _f(nxt, "y")) < 1e-6
        # ... with the heading and curvature it ended with.
        k = prev[0]
        k_end = _f(k, "curvEnd", k.get("curvature", "0"))
        length = _f(prev, "length")
        k_start = _f(k, "curvStart", k.get("curvature", "0"))
        assert _f(nxt, "hdg") == pytest.approx(
            _f(prev, "hdg") + 0.5 * (k_start + k_end) * length, abs=1e-12)
        n = nxt[0]
        assert _f(n, "curvStart", n.get("curvature", "0")) == pytest.approx(k_end)
    s += _f(geoms[-1], "length")
    assert _f(road, "length") == pytest.approx(s)
    assert road.find("elevationProfile/elevation") is not None
    crg = road.find("surface/CRG")
    assert crg is not None and crg.get("file") == "road.crg" and crg.get("mode") == "attached"


def _qc_opendrive() -> str | None:
    env = os.environ.get("MOTOPROFILE_QC_OPENDRIVE")
    if env and Path(env).exists():
        return env
    return shutil.which("qc_opendrive")


def test_opendrive_passes_the_asam_quality_checker(tmp_path: Path) -> None:
    tool = _qc_opendrive()
    if tool is None:
        pytest.skip("asam-qc-opendrive not installed (.ci/setup.d/40-opendrive-qc.sh installs "
                    "it into its own venv and sets MOTOPROFILE_QC_OPENDRIVE)")
    xodr = _xodr(tmp_path)
    report = tmp_path / "report.xqar"
    config = tmp_path / "qc.xml"
    config.write_text(
        '<?xml version="1.0" encoding="UTF-8"?>\n<Config>\n'
        f'  <Param name="InputFile" value="{xodr}"/>\n'
        '  <CheckerBundle application="xodrBundle">\n'
        f'    <Param name="resultFile" value="{report}"/>\n'
        "  </CheckerBundle>\n</Config>\n", encoding="utf-8")
    subprocess.run([tool, "-c", str(config)], check=True, capture_output=True, timeout=300,
                   cwd=tmp_path)
    root = ET.parse(report).getroot()
    checkers = root.findall(".//Checker")
    assert len(checkers) >= 20
    # Every checker ran (or was skipped for a feature the file does not use)
    # and none found an issue; the schema check is among those that ran.
    assert {c.get("status") for c in checkers} <= {"completed", "skipped"}
    issues = [(c.get("checkerId"), i.get("description")) for c in checkers
              for i in c.findall("Issue")]
    assert issues == []
    schema = [c for c in checkers if c.get("checkerId") == "check_asam_xodr_xml_valid_schema"]
    assert schema and schema[0].get("status") == "completed"


def test_speed_csv_columns(tmp_path: Path) -> None:
    layout = ClassLayout(np.array([0.0, 300.0, 900.0]), np.array([1, 3]))
    traj = Trajectory(900.0, [TrapezoidCurve(400.0, 30.0, 60.0, -0.02)])
    prof = speed_profile(layout, traj, BUILTIN_RIDERS["advanced"])
    ts = resample(prof, traj, layout)
    path = write_speed_csv(tmp_path / "speed.csv", ts)
    with path.open() as f:
        rows = list(csv.reader(f))
    assert ",".join(rows[0]) == SPEED_CSV_HEADER  # docs/architecture.md §4.12
    body = np.array([[float(x) for x in r[:6]] for r in rows[1:]])
    assert body.shape[0] == ts.t_s.size
    np.testing.assert_allclose(body[:, 0], ts.t_s, atol=5e-5)
    np.testing.assert_allclose(body[:, 2], ts.speed_mps, atol=5e-5)
    assert {r[6] for r in rows[1:]} == {"B", "D"}
    # A right curve: negative curvature and lateral acceleration.
    assert body[:, 5].min() == pytest.approx(-0.02, rel=1e-6) and body[:, 4].min() < 0

"""Tests of replay.crg: the OpenCRG reader, against pycrg (the official OpenCRG C library)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pycrg
import pytest

from onboard.errors import InputError
from onboard.profile import classify_profile
from replay.crg import SUPPORTED_FORMATS, CrgRoad, read_crg

DIR = Path(__file__).resolve().parents[2] / "../shared/data/opencrg"
SAMPLES = [
    "belgian_block.crg",
    "handmade_arc.crg",
    "handmade_curved_minimalist.crg",
    "handmade_straight.crg",
    "handmade_straight_minimalist.crg",
]
#: For tests of the ASAM sample files; everything else writes its own files.
needs_samples = pytest.mark.skipif(
    not DIR.exists(),
    reason="../shared/data/opencrg not present (a user's clone): OpenCRG sample files",
)


def _reference(path: Path) -> pycrg.CrgGrid:
    # The C library without modifiers: the data as stored, which read_crg returns.
    with pycrg.DataSet.open(path, apply_modifiers=False) as dataset:
        return dataset.grid()


def _assert_same_as_pycrg(road: CrgRoad, path: Path) -> None:
    grid = _reference(path)
    np.testing.assert_allclose(road.u_m, grid.u, rtol=0, atol=1e-9)
    np.testing.assert_allclose(road.v_m, grid.v, rtol=0, atol=1e-9)
    # OpenCRG keeps z in float32; text files are parsed to float64 here.
    assert road.z_m.shape == grid.z.shape
    np.testing.assert_allclose(road.z_m, grid.z, rtol=1e-6, atol=1e-9, equal_nan=True)
    for ours, theirs in [
        (road.x_m, grid.x), (road.y_m, grid.y), (road.phi_rad, grid.phi),
        (road.banking_mpm, grid.bank), (road.ref_z_m, grid.ref_z),
    ]:
        np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=1e-9)
    # slope[0] is not used by OpenCRG (it keeps the file's placeholder there).
    np.testing.assert_allclose(road.slope_mpm[1:], grid.slope[1:], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(road.elevation_m, grid.elevation, rtol=1e-6, atol=1e-9,
                               equal_nan=True)


# --- the ASAM sample files ------------------------------------------------------


@needs_samples
@pytest.mark.shared_data
@pytest.mark.parametrize("name", SAMPLES)
def test_sample_file_reads_like_pycrg(name: str) -> None:
    road = read_crg(DIR / name)
    _assert_same_as_pycrg(road, DIR / name)
    assert not road.u_m.flags.writeable and not road.z_m.flags.writeable


@needs_samples
@pytest.mark.shared_data
def test_belgian_block_header() -> None:
    road = read_crg(DIR / "belgian_block.crg")
    assert road.data_format == "KRBI"
    assert road.z_m.shape == (1001, 341)  # 10 m x 3.4 m at 1 cm
    assert road.u_m[0] == 730.0 and road.u_m[-1] == pytest.approx(740.0)
    assert road.du_m == pytest.approx(0.01, rel=1e-12)
    assert road.length_m == pytest.approx(10.0)
    assert road.v_m[0] == pytest.approx(-1.7) and road.v_m[-1] == pytest.approx(1.7)
    assert road.road["reference_line_start_phi"] == pytest.approx(2.6527974605560303)
    assert int(np.isnan(road.z_m).sum()) == 22228  # edges without data, as pycrg counts
    assert int(road.complete_lines.sum()) == 308
    assert road.modifiers is None and road.options is None
    assert "belgian_block.crg" in road.comment


@needs_samples
@pytest.mark.shared_data
def test_handmade_files_headers() -> None:
    arc = read_crg(DIR / "handmade_arc.crg")
    assert arc.data_format == "LRFI"
    assert arc.du_m == 4.0 and arc.u_m[-1] == 88.0  # the U: line (x, 1 m) is ignored
    np.testing.assert_allclose(arc.v_m, [-1.5, -1.25, -1.0, 0.0, 1.0, 1.25, 1.5])
    # Headings 0, 0.125, ..., 1.0 then 2.125 ...: 0.125 rad per 4 m segment.
    assert arc.curvature_1pm[2] == pytest.approx(0.125 / 4.0)
    assert np.isnan(arc.curvature_1pm[[0, -1]]).all()
    straight = read_crg(DIR / "handmade_straight.crg")
    np.testing.assert_allclose(straight.v_m, np.linspace(-1.5, 1.5, 7))
    assert int(np.isnan(straight.z_m).sum()) == 3  # the three *missing* values
    np.testing.assert_allclose(straight.y_m, 0.0)
    # The minimalist file gives no v_right: the C library starts at v = 0
    # (the MATLAB tools would centre the sections).
    minimal = read_crg(DIR / "handmade_straight_minimalist.crg")
    np.testing.assert_allclose(minimal.v_m, np.linspace(0.0, 3.0, 7))
    np.testing.assert_array_equal(minimal.z_m, straight.z_m)


@needs_samples
@pytest.mark.shared_data
def test_belgian_block_is_class_e() -> None:
    # Thesis Section 3.2.4 classifies the centre line of each CRG track. This
    # sample is only 10 m long: a single line votes with three bands (1, 2 and
    # 4 cycles/m) of few spectral lines each, and the 308 complete lines
    # scatter by a factor ~4 in G_d(n0), straddling E and F. The PSD averaged
    # over all complete long sections is the stable estimate of the surface.
    road = read_crg(DIR / "belgian_block.crg")
    result = classify_profile(road.z_m[:, road.complete_lines], road.du_m)
    assert result.road_class == "E"
    assert result.bands_used == 3
    # Measured 6.918e-3 m^3 (class E spans 2.05e-3 .. 8.19e-3). Deterministic:
    # the 1 % allows for FFT round-off and library versions, not for changes
    # of method, which must update this number on purpose.
    assert result.gd_n0_m3 == pytest.approx(6.918e-3, rel=0.01)
    centre = classify_profile(road.z_m[:, np.argmin(np.abs(road.v_m))], road.du_m)
    # The centre line alone reads 1.133e-2 m^3, just above the E/F limit.
    assert centre.gd_n0_m3 == pytest.approx(1.133e-2, rel=0.01)
    assert centre.road_class == "F"


# --- files written by pycrg in every format -------------------------------------


def _write(path: Path, fmt: str, positioned: bool) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(7)
    nu, nv = 57, 9
    v = (np.array([-2.0, -1.5, -1.2, -0.5, 0.0, 0.4, 1.0, 1.7, 2.5]) if positioned
         else np.linspace(-2.0, 2.0, nv))
    z = rng.normal(0.0, 0.01, (nu, nv))
    z[:3, 0] = np.nan  # NaN at the edges only, as OpenCRG allows
    z[10:12, -1] = np.nan
    phi = 0.3 + np.cumsum(np.full(nu - 1, 0.004))  # an arc of radius 125 m
    slope = 0.02 + 0.01 * np.sin(np.arange(nu - 1) / 5.0)
    bank = 0.01 * np.cos(np.arange(nu) / 7.0)
    pycrg.write(path, z, 0.5, v, phi, u0=12.0, x0=100.0, y0=-50.0, z0=3.0, slope=slope,
                banking=bank, fmt=fmt)
    return {"z": z, "v": v}


@pytest.mark.parametrize("positioned", [False, True], ids=["numbered", "positioned"])
@pytest.mark.parametrize("fmt", SUPPORTED_FORMATS)
def test_every_format_reads_like_pycrg(tmp_path: Path, fmt: str, positioned: bool) -> None:
    path = tmp_path / f"road_{fmt}.crg"
    written = _write(path, fmt, positioned)
    road = read_crg(path)
    assert road.data_format == fmt
    _assert_same_as_pycrg(road, path)
    np.testing.assert_allclose(road.v_m, written["v"], atol=1e-12)
    tolerance = 1e-7 if fmt in ("KRBI", "LRFI") else 1e-15  # single precision formats
    np.testing.assert_allclose(road.z_m, written["z"], rtol=0, atol=tolerance, equal_nan=True)
    assert road.curvature_1pm[5] == pytest.approx(0.004 / 0.5, rel=1e-5)
    with pycrg.DataSet.open(path, check=True):
        pass  # and the C library accepts the file with its consistency check


# --- broken files ------------------------------------------------------------------


@pytest.fixture
def krbi(tmp_path: Path) -> bytes:
    _write(tmp_path / "k.crg", "KRBI", positioned=True)
    return (tmp_path / "k.crg").read_bytes()


@pytest.fixture
def lrfi(tmp_path: Path) -> bytes:
    _write(tmp_path / "l.crg", "LRFI", positioned=False)
    return (tmp_path / "l.crg").read_bytes()


def _read(tmp_path: Path, content: bytes) -> CrgRoad:
    path = tmp_path / "broken.crg"
    path.write_bytes(content)
    return read_crg(path)


def test_truncated_binary_is_an_input_error(tmp_path: Path, krbi: bytes) -> None:
    with pytest.raises(InputError, match="truncated"):
        _read(tmp_path, krbi[: len(krbi) - 400])


def test_truncated_text_is_an_input_error(tmp_path: Path, lrfi: bytes) -> None:
    with pytest.raises(InputError, match="truncated"):
        _read(tmp_path, lrfi[: len(lrfi) - 35])  # cut inside a line
    whole_lines = lrfi[: lrfi.rindex(b"\n", 0, len(lrfi) - 300) + 1]
    with pytest.raises(InputError, match="truncated"):
        _read(tmp_path, whole_lines)  # cut between lines: fewer rows than end_u says


def _assert_well_formed(road: CrgRoad) -> None:
    """What every file that reads gives: shapes that fit, finite lines, u as its header says."""
    nu, nv = road.u_m.size, road.v_m.size
    assert nu >= 2 and nv >= 1
    assert road.z_m.shape == (nu, nv)
    assert not np.isinf(road.z_m).any()  # NaN marks a missing value, inf never reads
    for line in (road.x_m, road.y_m, road.phi_rad, road.slope_mpm, road.banking_mpm,
                 road.ref_z_m):
        assert line.shape == (nu,)
        assert np.isfinite(line).all()
    assert np.isfinite(road.v_m).all() and (np.diff(road.v_m) > 0).all()
    u0 = road.road.get("reference_line_start_u", 0.0)
    du = road.road.get("reference_line_increment", 0.01)  # OpenCRG's default, m
    np.testing.assert_allclose(road.u_m, u0 + du * np.arange(nu), rtol=0, atol=1e-9)


def _changed_values(road: CrgRoad, whole: CrgRoad) -> int:
    assert road.z_m.shape == whole.z_m.shape
    same = (road.z_m == whole.z_m) | (np.isnan(road.z_m) & np.isnan(whole.z_m))
    return int((~same).sum())


def test_every_cut_of_a_file_reads_or_raises_input_error(
    tmp_path: Path, krbi: bytes, lrfi: bytes
) -> None:
    # No crash, whatever is missing: each prefix either reads (when it ends
    # on a whole cross section that the header allows) or raises InputError.
    # A prefix that reads is the whole file's road: the header is all there,
    # so are all cross sections; at most the last text number lost digits.
    for content in (krbi, lrfi):
        whole = _read(tmp_path, content)
        read = 0
        for cut in range(0, len(content), 7):
            try:
                road = _read(tmp_path, content[:cut])
            except InputError:
                continue
            read += 1
            _assert_well_formed(road)
            assert road.road == whole.road
            assert road.data_format == whole.data_format
            np.testing.assert_array_equal(road.u_m, whole.u_m)
            np.testing.assert_array_equal(road.v_m, whole.v_m)
            assert _changed_values(road, whole) <= 1
        assert read >= 1  # the prefixes that end in the last cross section's padding


def test_corrupt_bytes_read_or_raise_input_error(tmp_path: Path, lrfi: bytes) -> None:
    # Three bytes changed either raise InputError or give a road that reads as
    # the bytes say: well formed, the grid of the uncorrupted file, and no
    # more than three elevations changed (a byte is inside at most one number;
    # one that merges or splits numbers changes their count, which raises).
    whole = _read(tmp_path, lrfi)
    rng = np.random.default_rng(0)
    read = 0
    for _ in range(300):
        corrupt = bytearray(lrfi)
        for index in rng.integers(0, len(corrupt), 3):
            corrupt[index] = int(rng.integers(0, 256))
        try:
            road = _read(tmp_path, bytes(corrupt))
        except InputError:
            continue
        read += 1
        _assert_well_formed(road)
        assert road.data_format == whole.data_format
        assert _changed_values(road, whole) <= 3
        if road.road == whole.road:  # header untouched: so are the axes
            np.testing.assert_array_equal(road.u_m, whole.u_m)
            np.testing.assert_array_equal(road.v_m, whole.v_m)
    assert read > 0  # the seed reaches the reading branch, not only the refusals


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (b"#:LRFI", b"#:LXFI", "'LXFI' is not supported"),
        (b"#:LRFI", b"#:    ", "no '#:' data format"),
        (b"D:reference line slope,m/m", b"D:reference line x,m", "'reference line x' is not"),
        (b"D:reference line slope,m/m", b"D:friction,-", "unknown data channel 'friction'"),
        (b"D:reference line phi,rad", b"D:reference line phi,deg", "must be in rad"),
        (b"D:long section 2,m", b"D:long section at v = 0.3,m", "both numbered and positioned"),
        (b"D:long section 2,m", b"D:long section 12,m", "numbered 1..9"),
        (b"$KD_DEFINITION", b"$ROAD_CRG_FILE\nother.crg\n$\n$KD_DEFINITION", "ROAD_CRG_FILE"),
        (b"reference_line_increment  =", b"reference_line_increment  = x", "not a finite number"),
        (b"$$$$$$$$", b"$$$ $$$$", "no data section"),
    ],
)
def test_unsupported_or_corrupt_header(
    tmp_path: Path, lrfi: bytes, old: bytes, new: bytes, message: str
) -> None:
    assert old in lrfi
    with pytest.raises(InputError, match=message):
        _read(tmp_path, lrfi.replace(old, new, 1))


def test_unreadable_number_is_an_input_error(tmp_path: Path, lrfi: bytes) -> None:
    data = lrfi.index(b"$" * 72) + 73
    row = lrfi.index(b"\n", data) + 1  # second data line: 12 channels take 2 lines
    broken = lrfi[:row] + b" 1.2.3.4.5" + lrfi[row + 10 :]
    with pytest.raises(InputError, match=r"value ' 1\.2\.3\.4\.5' of cross section 1, channel 9"):
        _read(tmp_path, broken)


def test_missing_or_empty_file_is_an_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="cannot read CRG file"):
        read_crg(tmp_path / "absent.crg")
    with pytest.raises(InputError, match="no data section"):
        _read(tmp_path, b"")

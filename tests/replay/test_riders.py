"""Tests of replay.riders: thesis Table 4.5 and rider TOML files."""

from __future__ import annotations

from pathlib import Path

import pytest

from replay.errors import RiderError
from replay.riders import BUILTIN_RIDERS, G_MPS2, builtin_rider, load_rider, resolve_rider


def test_table_4_5() -> None:
    # thesis Table 4.5: g_th and v(r) for A..E; F..H take E's speed.
    expected = {"beginner": (0.36, (36, 28, 17, 8, 5)), "advanced": (0.68, (48, 39, 23, 14, 8)),
                "expert": (1.00, (60, 50, 30, 20, 10))}
    for name, (g, v) in expected.items():
        r = BUILTIN_RIDERS[name]
        assert r.lateral_g == g and r.speed_mps[:5] == v and r.speed_mps[5:] == (v[-1],) * 3
        assert r.friction_mps2 == pytest.approx(g * G_MPS2)  # circle radius = g_th
    assert builtin_rider(" Expert ") is BUILTIN_RIDERS["expert"]


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "rider.toml"
    p.write_text(text, encoding="utf-8")
    return p


def test_rider_file(tmp_path: Path) -> None:
    p = _write(tmp_path, '[rider]\nname = "sporty"\nlateral_g = 0.8\nfriction_g = 0.9\n'
                         'brake_g = 0.7\n[rider.speed_mps]\nA = 55\nB = 42.5\nD = 15\n')
    r = resolve_rider(str(p))
    assert r.name == "sporty" and r.friction_used_g == 0.9
    # Missing classes take the speed of the next smoother class given.
    assert r.speed_mps == (55, 42.5, 42.5, 15, 15, 15, 15, 15)
    assert r.brake_mps2 == pytest.approx(0.7 * G_MPS2)
    assert r.accel_mps2 == pytest.approx(0.9 * G_MPS2)


@pytest.mark.parametrize(("text", "message"), [
    ('[rider]\nname = "x"\nlateral_g = 1.2\n[rider.speed_mps]\nA = 50\n', "mu = 1"),
    ('[rider]\nname = "x"\nlateral_g = 0.8\nfriction_g = 0.5\n[rider.speed_mps]\nA = 50\n',
     "exceeds the gg circle"),
    ('[rider]\nname = "x"\nlateral_g = 0.5\n[rider.speed_mps]\nA = -3\n', "class A"),
    ('[rider]\nname = "x"\nlateral_g = 0.5\n[rider.speed_mps]\nB = 30\n', "at least class A"),
    ('[rider]\nname = "x"\nlateral_g = 0.5\n[rider.speed_mps]\nA = 30\nZ = 3\n', "unknown road"),
    ('[rider]\nname = "x"\nlateral_gg = 0.5\n', "unknown keys"),
    ('[rider]\nname = "a b"\nlateral_g = 0.5\n[rider.speed_mps]\nA = 30\n', "file names"),
    ('[rider]\nname = "x"\nlateral_g = 0.5\naccel_g = 0.9\n[rider.speed_mps]\nA = 30\n',
     "accel_g"),
    ("rider = 3\n", "needs a \\[rider\\] table"),
    ("[rider\n", "not valid TOML"),
])
def test_impossible_or_malformed_riders(tmp_path: Path, text: str, message: str) -> None:
    with pytest.raises(RiderError, match=message):
        load_rider(_write(tmp_path, text))


def test_unknown_names() -> None:
    with pytest.raises(RiderError, match="unknown rider"):
        resolve_rider("racer")
    with pytest.raises(RiderError, match="no such rider file"):
        resolve_rider("missing.toml")


def test_a_folder_or_undecodable_rider_file_is_a_rider_error(tmp_path: Path) -> None:
    # onboard.fileio: a folder was an IsADirectoryError traceback before
    with pytest.raises(RiderError, match="a folder, not a rider file"):
        load_rider(tmp_path)
    latin = tmp_path / "latin.toml"
    latin.write_bytes(b'[rider]\nname = "J\xf6rg"\n')
    with pytest.raises(RiderError, match="cannot read rider file"):
        load_rider(latin)

"""Tests of onboard.decoded_csv: a decoded-signal CSV read as rides, in bounded parts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from onboard.decoded_csv import read_decoded_rides
from onboard.errors import SignalError
from onboard.signals import CANONICAL, concat, read_decoded_csv, write_decoded_csv
from onboard.simulation.ride import Leg, scenario_ride
from onboard.testing import retimed_csv
from onboard.vehicle import default_vehicle

UNIX_S = 1_700_000_000.0  # 2023-11-14T22:13:20Z


@pytest.fixture(scope="module")
def ride_lines(tmp_path_factory) -> list[str]:
    ride = scenario_ride(default_vehicle(), [Leg(200, "C", 10.0)], seed=3)
    path = tmp_path_factory.mktemp("ride") / "ride.csv"
    write_decoded_csv(path, ride.signals())
    return path.read_text().splitlines()


def _with_times(lines: list[str], path: Path, fn) -> Path:
    src = path.with_suffix(".orig.csv")
    src.write_text("\n".join(lines) + "\n")
    return retimed_csv(src, path, fn)


@pytest.mark.parametrize("factor", [1e3, 1e6, 1e9], ids=["ms", "us", "ns"])
def test_unix_time_in_ms_us_ns_gives_the_ride_in_seconds(ride_lines, tmp_path, factor) -> None:
    ref = read_decoded_csv(_with_times(ride_lines, tmp_path / "s.csv", lambda i, t: UNIX_S + t))
    path = _with_times(ride_lines, tmp_path / "x.csv", lambda i, t: (UNIX_S + t) * factor)
    got = read_decoded_rides(path)
    assert got.time_unit == {1e3: "ms", 1e6: "us", 1e9: "ns"}[factor]
    assert any("converted to s" in n for n in got.notes)
    (ride,) = got.rides
    sig = ride.signals()
    assert sig.n_samples == ref.n_samples
    assert sig.t0_s == pytest.approx(ref.t0_s, abs=1e-6)
    np.testing.assert_allclose(sig.speed_mps, ref.speed_mps, atol=1e-3, equal_nan=True)


def test_a_week_parked_is_two_rides_with_their_own_times(ride_lines, tmp_path) -> None:
    n = len(ride_lines) - 1
    week = 7 * 86400.0
    path = _with_times(ride_lines, tmp_path / "w.csv",
                       lambda i, t: t + (week if i >= n // 2 else 0.0))
    got = read_decoded_rides(path)
    assert [(r.first_row, r.last_row) for r in got.rides] == [(1, n // 2), (n // 2 + 1, n)]
    first, second = got.rides
    assert second.t_start_s - first.t_end_s == pytest.approx(week, abs=1.0)
    # Memory follows the rows: neither ride holds the week.
    assert first.signals().duration_s < 100 and second.signals().duration_s < 100
    with pytest.raises(SignalError, match="holds 2 rides"):
        read_decoded_csv(path)


def test_one_unix_time_glitch_row_is_dropped_and_counted(ride_lines, tmp_path) -> None:
    path = _with_times(ride_lines, tmp_path / "g.csv", lambda i, t: UNIX_S if i == 3000 else t)
    got = read_decoded_rides(path)
    assert got.glitch_rows == (3001,)
    assert any("row 3001" in n and "glitch" in n for n in got.notes)
    sig = got.rides[0].signals()
    assert sig.rejections["speed_mps/time_jump"] == 1
    assert "speed_mps/time_not_increasing" not in sig.rejections  # the rest is kept
    assert sig.duration_s == pytest.approx(len(ride_lines) / 200.0, abs=0.1)


@pytest.mark.parametrize("bad", ["1e300", "-1e300", "5e9"])
def test_a_time_beyond_2100_is_refused_naming_its_row(ride_lines, tmp_path, bad) -> None:
    lines = [*ride_lines, f"{bad},10,0.04,0.05,0"]
    path = tmp_path / "far.csv"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(SignalError, match=rf"row {len(lines) - 1}: t_s = .* is not a time"):
        read_decoded_rides(path)


@pytest.mark.parametrize(("factor", "match"), [
    (1e3, "fewer than one per second"),  # relative ms: 5 "s" between rows
    (1e6, "rows are 5000 s apart"),  # relative us: every row its own "ride"
])
def test_relative_times_in_another_unit_are_refused_with_a_hint(ride_lines, tmp_path, factor,
                                                                match) -> None:
    path = _with_times(ride_lines, tmp_path / "r.csv", lambda i, t: t * factor)
    with pytest.raises(SignalError, match=match):
        read_decoded_rides(path)


def test_parts_are_bounded_and_join_to_the_whole(ride_lines, tmp_path) -> None:
    # A 250 s hole inside the ride (less than the ride gap): one ride with a gap.
    path = _with_times(ride_lines, tmp_path / "h.csv", lambda i, t: t + (250.0 if i > 4000 else 0))
    (ride,) = read_decoded_rides(path).rides
    parts = list(ride.chunks(max_samples=1000))
    assert max(p.n_samples for p in parts) <= 1000
    whole = concat(list(ride.chunks()))
    joined = concat(parts)
    assert joined.n_samples == whole.n_samples and joined.gaps == whole.gaps
    assert joined.rejections == whole.rejections
    for q in CANONICAL:
        np.testing.assert_array_equal(joined.channel(q), whole.channel(q))


def test_too_few_samples_keeps_its_message(tmp_path) -> None:
    path = tmp_path / "short.csv"
    path.write_text("t_s,speed_mps,susp_front_m,susp_rear_m,lean_rad\n0,1,0.01,0.01,0\n")
    with pytest.raises(SignalError, match="speed_mps has 1 valid sample"):
        read_decoded_rides(path)

"""Tests of replay.track: a customer profile laid out as one virtual track."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from datetime import UTC, datetime

import numpy as np
import pytest
from testsupport.synthetic_profiles import synthetic_profile

from onboard.classified_log import LogHistograms, SecondRecord
from onboard.curves import Curve
from onboard.customer_profile import CustomerProfile, LogSummary
from onboard.histograms import HistogramTable
from replay.errors import TrackInputError
from replay.track import track_from_profile

_HIST = LogHistograms(HistogramTable.total([], "vertical"), HistogramTable.total([], "lateral"))


def _profile(records: Sequence[tuple[float, float, str | None]], curves: tuple[Curve, ...] = (),
             logs: tuple[tuple[int, float, float], ...] | None = None) -> CustomerProfile:
    """records: (t_s, distance_m, class); logs: (seconds, t_offset, distance_offset)."""
    secs = tuple(SecondRecord(t, d, d, c, None if c else "gap") for t, d, c in records)
    start = datetime(2026, 5, 1, tzinfo=UTC)
    if logs is None:
        logs = ((len(secs), 0.0, 0.0),)
    summaries = tuple(LogSummary(f"log{k}", start, float(n), 0.0, t0, d0, n)
                      for k, (n, t0, d0) in enumerate(logs))
    return CustomerProfile("bike-1", summaries, secs, curves, _HIST)


def test_records_become_segments_and_nulls_are_filled() -> None:
    p = _profile([(0, 10, None), (1, 10, "B"), (2, 10, "B"), (3, 0, None), (4, 10, "D"),
                  (5, 5, None), (6, 10, "A")])
    track = track_from_profile(p)
    np.testing.assert_allclose(track.layout.boundaries_m, [0, 30, 45, 55])
    np.testing.assert_array_equal(track.layout.class_index, [1, 3, 0])
    assert track.filled_m == 15.0
    assert any("without a class" in w for w in track.warnings)
    assert track.class_distance_m()["B"] == 30.0


def test_curves_are_placed_log_by_log() -> None:
    # Log 0's records add up to 40 m but its odometer says 45 m: the curve of
    # log 1 (20 m into it) must start 20 m after log 1's first record, at 60 m.
    recs = [(float(t), 10.0, "C") for t in range(4)] + [(4.0 + t, 10.0, "C") for t in range(6)]
    curve = Curve(5.0, 7.0, 45.0 + 20.0, 15.0, 0.02, 0.03, "left", 10.0, 0.3)
    p = _profile(recs, (curve,), logs=((4, 0.0, 0.0), (6, 4.0, 45.0)))
    track = track_from_profile(p)
    (c,) = track.trajectory.curves
    assert c.start_m == pytest.approx(60.0)


def test_gaps_are_reported() -> None:
    p = _profile([(0, 10, "B"), (1, 10, "B"), (5, 10, "B"), (6, 10, "B")])
    track = track_from_profile(p)
    assert track.length_m == 40.0
    assert any("1 gaps" in w and "3 s missing" in w for w in track.warnings)


@pytest.mark.parametrize(("records", "message"), [
    ([(0, 10, "Q")], "unknown road class"),
    ([(0, -1, "A")], "negative or non-finite"),
    ([(0, 10, None)], "no classified second"),
    ([(0, 0, "A")], "no distance"),
    ([], "no per-second records"),
])
def test_bad_profiles_are_refused(records: list[tuple[float, float, str | None]],
                                  message: str) -> None:
    with pytest.raises(TrackInputError, match=message):
        track_from_profile(_profile(records))


def test_synthetic_profile_and_bad_curves_are_reported() -> None:
    p = synthetic_profile(20.0, seed=2, log_km=5.0)
    assert len(p.logs) == 4
    bad = (*p.curves, replace(p.curves[0], length_m=0.0), replace(p.curves[1], length_m=1.0))
    track = track_from_profile(replace(p, curves=bad))
    assert abs(track.length_m - 20_000.0) < 40.0
    problems = sorted(i.problem for i in track.curve_issues)
    assert "zero_length" in problems and "contained" in problems
    assert any("curves repaired or dropped" in w for w in track.warnings)

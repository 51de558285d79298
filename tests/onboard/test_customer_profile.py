"""A customer's profile joins logs in time order with running time and distance."""

from __future__ import annotations

import json
from datetime import UTC, datetime, timedelta
from pathlib import Path

import pytest

from onboard.customer_profile import (
    from_json_dict,
    profile_from_logs,
    read_customer_profile,
    to_json_dict,
    write_customer_profile,
)
from onboard.errors import InputError, SchemaError
from onboard.pipeline import classify_signals
from onboard.simulation.ride import Leg, scenario_ride
from onboard.vehicle import default_vehicle

T0 = datetime(2026, 5, 1, 8, 0, tzinfo=UTC)


@pytest.fixture(scope="module")
def logs():
    v = default_vehicle()
    out = []
    for i, legs in enumerate(([Leg(250, "B", 12.0)],
                              [Leg(200, "D", 8.0, curve_radius_m=25.0, curve_length_m=80.0,
                                   curve_spacing_m=150.0)])):
        ride = scenario_ride(v, legs, seed=i)
        out.append(classify_signals(ride.signals(), v, vehicle_id="bike-9",
                                    start_time=T0 + timedelta(hours=i), source_digest=str(i)))
    return out


def test_join_in_time_order(logs) -> None:
    p = profile_from_logs("bike-9", reversed(logs))  # order of arrival does not matter
    first, second = logs
    assert [x.log_id for x in p.logs] == [first.log_id, second.log_id]
    assert len(p.seconds) == len(first.seconds) + len(second.seconds)
    assert p.logs[1].t_offset_s == first.duration_s
    assert p.logs[1].distance_offset_m == first.distance_m
    k = len(first.seconds)
    assert p.seconds[k].t_s == pytest.approx(first.duration_s + second.seconds[0].t_s)
    assert p.curves and p.curves[0].start_distance_m >= first.distance_m
    assert p.histograms.vertical.total_s == (first.histograms.vertical.total_s
                                             + second.histograms.vertical.total_s)
    assert p.distance_m == pytest.approx(first.distance_m + second.distance_m)


def test_round_trip_and_file(logs, tmp_path: Path) -> None:
    p = profile_from_logs("bike-9", logs)
    doc = to_json_dict(p)
    assert doc["schema"] == "motoprofile.customer-profile/1"
    assert to_json_dict(from_json_dict(json.loads(json.dumps(doc)))) == doc
    write_customer_profile(tmp_path / "c.json", p)
    assert read_customer_profile(tmp_path / "c.json") == p


def test_bad_documents(logs, tmp_path: Path) -> None:
    doc = to_json_dict(profile_from_logs("bike-9", logs))
    with pytest.raises(SchemaError, match="upgrade motoprofile"):
        from_json_dict({**doc, "schema": "motoprofile.customer-profile/2"})
    with pytest.raises(SchemaError, match="must not decrease"):
        from_json_dict({**doc, "seconds": list(reversed(doc["seconds"]))})
    with pytest.raises(SchemaError, match="seconds"):
        from_json_dict({**doc, "seconds": doc["seconds"][:-1]})
    (tmp_path / "t.json").write_text(json.dumps(doc)[:500])
    with pytest.raises(SchemaError, match="truncated"):
        read_customer_profile(tmp_path / "t.json")
    with pytest.raises(InputError, match="other vehicles"):
        profile_from_logs("someone-else", logs)


def test_empty_profile() -> None:
    p = profile_from_logs("nobody", [])
    assert p.start_time is None and p.seconds == () and p.histograms.vertical.total_s == 0
    assert from_json_dict(to_json_dict(p)) == p

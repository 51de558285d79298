"""How sure a second's class is: G_d(n0) estimate and class margin in the classified log.

Issue 16 ("beyond the thesis"): each classified second carries its
``gd_n0_m3`` and ``class_margin_dec``, additive to
``motoprofile.classified-log/1`` (older logs, without them, stay valid).
"""

from __future__ import annotations

import copy
import json
from datetime import UTC, datetime

import numpy as np
import pytest

from onboard.classified_log import (
    from_json_dict,
    to_json_dict,
    validate_classified_log,
)
from onboard.pipeline import classify_signals
from onboard.roughness import classify_roughness
from onboard.simulation.ride import simulate_ride
from onboard.simulation.road import stationary_road
from onboard.vehicle import default_vehicle

VEHICLE = default_vehicle()


@pytest.fixture(scope="module")
def log():
    road = stationary_road("C", 20.0 * 25.0 + 10.0, seed=2)
    speed = np.concatenate([np.zeros(2000), np.full(20000, 20.0)])
    ride = simulate_ride(VEHICLE, road, speed, fs_hz=100.0, seed=2)
    return classify_signals(ride.signals(), VEHICLE, vehicle_id="bike-1", source_digest="d",
                            start_time=datetime(2026, 1, 1, tzinfo=UTC)), ride


def test_classified_seconds_carry_estimate_and_margin(log) -> None:
    doc, ride = log
    r = classify_roughness(VEHICLE, 100.0, ride.speed_mps, ride.susp_front_m, ride.susp_rear_m)
    classified = [s for s in doc.seconds if s.road_class is not None]
    assert len(classified) > 10
    for sec in doc.seconds:
        k = int(sec.t_s)
        if sec.road_class is None:
            assert sec.gd_n0_m3 is None and sec.class_margin_dec is None
            continue
        # Written to 4 significant digits and 0.001 decade.
        assert sec.gd_n0_m3 == pytest.approx(r.gd_n0_m3[k], rel=5e-4)
        assert sec.class_margin_dec == pytest.approx(r.margin_dec[k], abs=5e-4)
        assert sec.class_margin_dec >= 0.0


def test_json_round_trip_and_validation(log) -> None:
    doc, _ = log
    d = json.loads(json.dumps(to_json_dict(doc)))
    assert validate_classified_log(d) == []
    assert from_json_dict(d) == doc
    rec = next(s for s in d["seconds"] if s["class"] is not None)
    assert set(rec) >= {"gd_n0_m3", "class_margin_dec"}
    nulls = [s for s in d["seconds"] if s["class"] is None]
    assert nulls and all("gd_n0_m3" not in s for s in nulls)


def test_older_logs_without_them_still_validate(log) -> None:
    doc, _ = log
    d = to_json_dict(doc)
    for s in d["seconds"]:
        s.pop("gd_n0_m3", None)
        s.pop("class_margin_dec", None)
    assert validate_classified_log(d) == []
    back = from_json_dict(d)
    assert all(s.gd_n0_m3 is None and s.class_margin_dec is None for s in back.seconds)


@pytest.mark.parametrize(("key", "value", "message"), [
    ("gd_n0_m3", -1.0, "> 0"), ("gd_n0_m3", 0.0, "> 0"), ("class_margin_dec", -0.1, ">= 0"),
    ("class_margin_dec", "0.2", ">= 0"), ("gd_n0_m3", True, "> 0")])
def test_bad_values_are_named(log, key: str, value: object, message: str) -> None:
    d = copy.deepcopy(to_json_dict(log[0]))
    i = next(i for i, s in enumerate(d["seconds"]) if s["class"] is not None)
    d["seconds"][i][key] = value
    problems = validate_classified_log(d)
    assert any(p.startswith(f"seconds[{i}].{key}") and message in p for p in problems)


def test_no_estimate_on_a_second_without_class(log) -> None:
    d = copy.deepcopy(to_json_dict(log[0]))
    i = next(i for i, s in enumerate(d["seconds"]) if s["class"] is None)
    d["seconds"][i]["class_margin_dec"] = 0.1
    assert any(f"seconds[{i}].class_margin_dec: must be null" in p
               for p in validate_classified_log(d))

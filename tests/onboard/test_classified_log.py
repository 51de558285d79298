"""Tests of onboard.classified_log: schema v1, round trips, every validator rule, ids."""

from __future__ import annotations

import copy
import json
import math
import re
import uuid
from datetime import UTC, datetime, timedelta, timezone

import numpy as np
import pytest

from onboard.classified_log import (
    SCHEMA,
    ClassifiedLog,
    SecondRecord,
    VehicleModelRef,
    from_json_dict,
    histograms_from_records,
    make_log_id,
    read_classified_log,
    summarise,
    to_json_dict,
    validate_classified_log,
    vehicle_fingerprint,
    write_classified_log,
)
from onboard.curves import Curve, CurveDetector
from onboard.errors import InputError, SchemaError
from onboard.histograms import LateralHistogram, VerticalHistogram

START = datetime(2024, 5, 1, 10, 0, 0, tzinfo=UTC)
FINGERPRINT = vehicle_fingerprint({"name": "demo", "sprung_mass_kg": 280.0})

RECORDS = (
    SecondRecord(0.0, 1.0, 1.0, None, "standstill"),
    SecondRecord(1.0, 8.0, 8.0, "A"),
    SecondRecord(2.0, 12.0, 12.0, "B", curvature_1pm=0.02),
    SecondRecord(3.0, 12.5, 12.5, "B", curvature_1pm=0.03),
    SecondRecord(4.0, 0.0, None, None, "gap"),
    SecondRecord(5.0, 20.0, 20.0, "C"),
    SecondRecord(6.0, 64.0, 64.0, "A"),  # above the 62.5 m/s top edge
    SecondRecord(7.0, 30.0, 30.0, "B", curvature_1pm=0.05),  # 4.6 g: an invalid lateral cell
    SecondRecord(8.0, 0.5, 0.5, None, "standstill"),
)
CURVE = Curve(
    start_t_s=2.0,
    end_t_s=4.0,
    start_distance_m=9.0,
    length_m=24.5,
    mean_curvature_1pm=0.025,
    max_curvature_1pm=0.031,
    direction="left",
    mean_speed_mps=12.25,
    max_lean_rad=0.4,
)


def make_log(**changes):
    fields = dict(
        log_id=make_log_id("veh-42", START, "abc123"),
        vehicle_id="veh-42",
        start_time=START,
        duration_s=9.5,
        distance_m=150.0,
        vehicle_model=VehicleModelRef("demo", FINGERPRINT, {"source": "built-in"}),
        classifier={"window_s": 1.0, "method": "appendix-b"},
        seconds=RECORDS,
        curves=(CURVE,),
        histograms=histograms_from_records(RECORDS),
        rejected_frames={"bad_crc": 3},
        software="motoprofile 0.1.0",
    )
    fields.update(changes)
    return ClassifiedLog(**fields)


def good_dict():
    return to_json_dict(make_log())


# -- shape and round trips -----------------------------------------------------------------


def test_document_shape():
    d = good_dict()
    assert d["schema"] == SCHEMA == "motoprofile.classified-log/1"
    assert d["start_time"] == "2024-05-01T10:00:00Z"
    assert d["vehicle_model"] == {"source": "built-in", "name": "demo", "fingerprint": FINGERPRINT}
    assert d["seconds"][4] == {
        "t_s": 4.0,
        "distance_m": 0.0,
        "speed_mps": None,
        "class": None,
        "reason": "gap",
        "curvature_1pm": None,
    }
    assert d["seconds"][1]["class"] == "A" and d["seconds"][1]["reason"] is None
    assert d["unclassified_seconds"] == {"standstill": 2, "gap": 1}
    v, lat = d["histograms"]["vertical"], d["histograms"]["lateral"]
    assert v["rows"] == list("ABCDEFGH") and len(v["counts"]) == 8
    assert v["speed_bins_mps"] == list(range(5, 61, 5))
    assert lat["rows"][0] == pytest.approx(0.3924, rel=1e-12) and len(lat["counts"]) == 12
    assert v["counts"][0][11] == 1 and v["above_top_speed_s"] == 1
    assert lat["invalid_cell_s"] == 1
    assert set(d["curves"][0]) == {
        "start_t_s", "end_t_s", "start_distance_m", "length_m", "mean_curvature_1pm",
        "max_curvature_1pm", "direction", "mean_speed_mps", "max_lean_rad",
    }  # fmt: skip
    assert "gps" not in d


def test_round_trip_dict_and_file(tmp_path):
    log = make_log(gps={"fixes": 120})
    assert from_json_dict(to_json_dict(log)) == log
    path = tmp_path / "ride.json"
    write_classified_log(path, log)
    assert read_classified_log(path) == log
    assert [p.name for p in tmp_path.iterdir()] == ["ride.json"]  # no temporary left over
    text = path.read_text(encoding="utf-8")
    assert "NaN" not in text and "Infinity" not in text


def test_nan_becomes_null_where_allowed():
    recs = (SecondRecord(0.0, 0.0, math.nan, None, "gap", curvature_1pm=math.nan),)
    d = to_json_dict(make_log(seconds=recs, histograms=histograms_from_records(recs), curves=()))
    assert d["seconds"][0]["speed_mps"] is None
    assert d["seconds"][0]["curvature_1pm"] is None
    json.dumps(d, allow_nan=False)


def test_nan_where_not_allowed_is_an_error():
    with pytest.raises(SchemaError, match="duration_s: must be a finite number"):
        to_json_dict(make_log(duration_s=math.nan))
    with pytest.raises(InputError, match="no time zone"):
        to_json_dict(make_log(start_time=datetime(2024, 5, 1, 10)))


def test_start_time_in_another_zone_is_written_in_utc():
    cest = timezone(timedelta(hours=2))
    d = to_json_dict(make_log(start_time=datetime(2024, 5, 1, 12, 0, 0, 500, tzinfo=cest)))
    assert d["start_time"] == "2024-05-01T10:00:00.000500Z"


def test_pipeline_output_validates():
    # detector + streaming histograms, as the onboard pipeline uses them, give a valid log
    fs = 50
    n = 20 * fs
    speed = np.full(n, 15.0)
    lean = np.zeros(n)
    lean[4 * fs : 12 * fs] = -0.3
    det = CurveDetector(fs)
    outs = [det.push(speed[i : i + 77], lean[i : i + 77]) for i in range(0, n, 77)]
    outs.append(det.finish())
    curv = np.concatenate([o.mean_abs_curvature_1pm for o in outs])
    curves = tuple(c for o in outs for c in o.curves)
    vert, lat = VerticalHistogram(), LateralHistogram()
    recs = []
    for k in range(20):
        v = float(speed[k * fs : (k + 1) * fs].mean())
        c = None if math.isnan(curv[k]) else float(curv[k])
        recs.append(SecondRecord(float(k), v * 1.0, v, "B", curvature_1pm=c))
        vert.add(1, v, v)
        lat.add(math.nan if c is None else c, v, v)
    log = make_log(
        seconds=tuple(recs),
        curves=curves,
        duration_s=20.0,
        distance_m=300.0,
        histograms=histograms_from_records(recs),
    )
    d = to_json_dict(log)
    assert d["histograms"]["vertical"] == vert.to_json()
    assert d["histograms"]["lateral"] == lat.to_json()
    assert sum(map(sum, d["histograms"]["lateral"]["counts"])) == 8
    assert len(d["curves"]) == 1 and d["curves"][0]["direction"] == "left"


# -- validator: one test per rule ------------------------------------------------------------


def _set(path, value):
    def f(d):
        *head, last = path
        for k in head:
            d = d[k]
        d[last] = value

    return f


def _delete(path):
    def f(d):
        *head, last = path
        for k in head:
            d = d[k]
        del d[last]

    return f


RULES = [
    (_delete(["log_id"]), "log_id: missing"),
    (_set(["log_id"], ""), "log_id: must be a non-empty string"),
    (_set(["vehicle_id"], 42), "vehicle_id: must be a non-empty string"),
    (_set(["software"], None), "software: must be"),
    (_set(["start_time"], "2024-05-01T12:00:00+02:00"), "start_time: must be an ISO 8601 time"),
    (_set(["start_time"], "2024-05-01T10:00:00"), "start_time"),
    (_set(["start_time"], "yesterday"), "start_time"),
    (_set(["duration_s"], -1.0), "duration_s: must be a finite number >= 0"),
    (_set(["distance_m"], "far"), "distance_m: must be a finite number"),
    (_set(["vehicle_model"], "demo"), "vehicle_model: must be an object"),
    (_set(["vehicle_model", "fingerprint"], "abc"), "vehicle_model.fingerprint"),
    (_delete(["vehicle_model", "name"]), "vehicle_model.name"),
    (_set(["classifier"], [1, 2]), "classifier: must be an object"),
    (_set(["gps"], "on"), "gps: must be an object"),
    (_set(["classifier", "window_s"], math.inf), "classifier: must be plain JSON"),
    (_set(["vehicle_model", "mass_kg"], np.float32(3)), "vehicle_model: must be plain JSON"),
    (_set(["rejected_frames"], {"bad_crc": -1}), "rejected_frames: must be an object"),
    (_set(["unclassified_seconds"], {"standstill": 2}), "does not match the per-second records"),
    (_set(["seconds"], {}), "seconds: must be a list"),
    (_set(["seconds", 3, "t_s"], 2.0), r"seconds\[3\].t_s: 2.0 does not increase"),
    (_set(["seconds", 8, "t_s"], 9.0), r"seconds\[8\].t_s: the second \[9.0, 10.0\) ends after"),
    (_set(["seconds", 1, "t_s"], math.nan), r"seconds\[1\].t_s: must be a finite number"),
    (_set(["seconds", 1, "class"], "Z"), r"seconds\[1\].class: must be one of"),
    (_set(["seconds", 1, "reason"], "gap"), r"seconds\[1\].reason: must be null"),
    (_set(["seconds", 0, "reason"], None), r"seconds\[0\].reason: an unclassified second needs"),
    (_set(["seconds", 0, "reason"], "Standstill!"), r"seconds\[0\].reason"),
    (_set(["seconds", 2, "speed_mps"], -12.0), r"seconds\[2\].speed_mps"),
    (_set(["seconds", 2, "curvature_1pm"], "tight"), r"seconds\[2\].curvature_1pm"),
    (_set(["seconds", 2, "distance_m"], -1.0), r"seconds\[2\].distance_m"),
    (_delete(["seconds", 2, "class"]), r"seconds\[2\]: missing \['class'\]"),
    (_set(["seconds", 2], 7), r"seconds\[2\]: must be an object"),
    (_set(["distance_m"], 100.0), "less than the 148.0 m of the per-second records"),
    (_set(["curves"], None), "curves: must be a list"),
    (_delete(["curves", 0, "length_m"]), r"curves\[0\]: missing \['length_m'\]"),
    (_set(["curves", 0, "length_m"], -5.0), r"curves\[0\]: \['length_m'\] must be finite"),
    (_set(["curves", 0, "direction"], "up"), r"curves\[0\].direction"),
    (_set(["curves", 0, "end_t_s"], 1.0), r"curves\[0\]: end_t_s 1.0 must be after"),
    (_set(["curves", 0, "end_t_s"], 11.0), r"curves\[0\].end_t_s: 11.0 is after duration_s"),
    (_set(["curves", 0, "mean_curvature_1pm"], 0.5), "mean_curvature_1pm exceeds"),
    (_set(["curves", 0, "max_lean_rad"], 2.0), "must be below pi/2"),
    (_set(["histograms"], []), "histograms: must be an object"),
    (_delete(["histograms", "lateral"]), "histograms.lateral: missing"),
    (lambda d: d["histograms"]["vertical"]["counts"].pop(), "vertical.counts: must be a list of 8"),
    (lambda d: d["histograms"]["lateral"]["counts"][0].append(0), r"lateral.counts\[0\]"),
    (_set(["histograms", "vertical", "counts", 0, 0], -1), r"vertical.counts\[0\]\[0\]"),
    (_set(["histograms", "vertical", "counts", 3, 3], 5), r"cell\(s\) disagree with the per-sec"),
    (_set(["histograms", "lateral", "distance_m", 11, 0], 9.0), "lateral.distance_m: disagrees"),
    (_set(["histograms", "vertical", "above_top_speed_s"], 0), "vertical.above_top_speed_s: 0 but"),
    # physical bounds (issue 15 item 1): what a motorcycle can do
    (_set(["duration_s"], 1.7e308), "duration_s: .* longer than a log may be"),
    (_set(["duration_s"], 8 * 86400.0), "duration_s: .* longer than a log may be"),
    (_set(["distance_m"], 1.7e308), "distance_m: .* faster than 120 m/s on average"),
    (_set(["seconds", 2, "speed_mps"], 121.0), r"seconds\[2\].speed_mps: 121.0 m/s is above 120"),
    (_set(["seconds", 2, "distance_m"], 121.0), r"seconds\[2\].distance_m: 121.0 m in one second"),
    (_set(["seconds", 2, "curvature_1pm"], 11.0), r"seconds\[2\].curvature_1pm: 11.0 1/m is above"),
    (_set(["seconds", 3, "t_s"], 2.5), r"seconds\[3\].t_s: 2.5 starts 0.5 s after the previous"),
    (_set(["curves", 0, "max_curvature_1pm"], 11.0), r"curves\[0\].max_curvature_1pm: 11.0"),
    (_set(["curves", 0, "mean_speed_mps"], 121.0), r"curves\[0\].mean_speed_mps: 121.0"),
    (_set(["curves", 0, "length_m"], 241.0), r"curves\[0\].length_m: 241.0 m in 2 s"),
    (_set(["curves", 0, "start_distance_m"], 151.0), r"curves\[0\].start_distance_m: 151.0"),
    (lambda d: d["curves"].extend([d["curves"][0]] * 10), "curves: 11 curves in 9.5 s"),
    (_set(["rejected_frames"], {"bad_crc": 10**9}), "rejected_frames: a count above 950000"),
    (_set(["rejected_frames"], {f"r{k}": 1 for k in range(300)}), "rejected_frames: 300 reasons"),
    (_set(["rejected_frames"], {"x" * 101: 1}), "rejected_frames: must be an object of reason"),
    (_set(["unclassified_seconds"], {"a\nb": 1}), "unclassified_seconds: must be an object"),
    # closed document (issue 15 item 4): unknown keys refused, not dropped
    (_set(["junk"], "x" * 1000), "'junk': unknown key"),
    (_set(["seconds", 2, "x"], 1), r"seconds\[2\]: unknown key\(s\) 'x'"),
    (_set(["curves", 0, "x"], 1), r"curves\[0\]: unknown key\(s\) 'x'"),
    (_set(["histograms", "diagonal"], {}), "histograms: unknown key 'diagonal'"),
    (_set(["histograms", "vertical", "invalid_cell_s"], 0), "histograms.vertical: unknown key"),
    # free objects: plain JSON, not nested too deep, not too large (issue 15 item 2)
    (_set(["classifier", "deep"], json.loads("[" * 40 + "]" * 40)), "classifier: nested deeper"),
    (_set(["gps", "deep"], json.loads('{"a":' * 40 + "1" + "}" * 40)), "gps: nested deeper"),
    (_set(["classifier", "big"], "x" * 70000), "classifier: more than 65536 bytes"),
    (_set(["vehicle_model", "big"], ["y" * 1000] * 70), "vehicle_model: more than 65536"),
]  # fmt: skip


@pytest.mark.parametrize("mutate, match", RULES)
def test_validator_rule(mutate, match):
    d = good_dict()
    d["gps"] = {}
    assert validate_classified_log(d) == []
    mutate(d)
    problems = validate_classified_log(d)
    assert any(re.search(match, p) for p in problems), problems
    with pytest.raises(SchemaError, match="invalid classified log"):
        from_json_dict(d)


def test_validator_returns_every_problem():
    d = good_dict()
    d["log_id"] = ""
    d["seconds"][1]["class"] = "Z"
    d["curves"][0]["direction"] = "up"
    problems = validate_classified_log(d)
    assert len(problems) >= 3
    with pytest.raises(SchemaError) as err:
        from_json_dict(d)
    for key in ("log_id", "seconds[1].class", "curves[0].direction"):
        assert key in str(err.value)


def test_schema_versions():
    d = good_dict()
    d["schema"] = "motoprofile.classified-log/2"
    (msg,) = validate_classified_log(d)
    assert "'motoprofile.classified-log/2' is not supported" in msg
    assert "'motoprofile.classified-log/1'" in msg and "upgrade motoprofile" in msg
    with pytest.raises(SchemaError, match="upgrade motoprofile"):
        from_json_dict(d)
    d["schema"] = "motoprofile.damage-matrix/1"
    assert "not a motoprofile classified log" in validate_classified_log(d)[0]
    del d["schema"]
    assert "not a motoprofile classified log" in validate_classified_log(d)[0]
    assert "must be a JSON object" in validate_classified_log([1, 2])[0]


def test_many_problems_are_summarised_in_the_error():
    d = good_dict()
    for r in d["seconds"]:
        r["distance_m"] = -1.0
    d["seconds"] = d["seconds"] * 5
    with pytest.raises(SchemaError, match=r"and \d+ more problem"):
        from_json_dict(d)


# -- files -----------------------------------------------------------------------------------


def test_truncated_file_is_a_schema_error(tmp_path):
    path = tmp_path / "ride.json"
    write_classified_log(path, make_log())
    text = path.read_text(encoding="utf-8")
    path.write_text(text[: len(text) // 2], encoding="utf-8")
    with pytest.raises(SchemaError, match="truncated"):
        read_classified_log(path)
    path.write_text("", encoding="utf-8")
    with pytest.raises(SchemaError, match="not valid JSON"):
        read_classified_log(path)


def test_other_bad_files(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        read_classified_log(tmp_path / "missing.json")
    p = tmp_path / "nan.json"
    d = good_dict()
    p.write_text(json.dumps(d).replace('"duration_s": 9.5', '"duration_s": NaN'), "utf-8")
    with pytest.raises(SchemaError, match="NaN is not valid JSON"):
        read_classified_log(p)
    p.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(SchemaError, match="not UTF-8"):
        read_classified_log(p)
    bad = copy.deepcopy(d)
    bad["seconds"][1]["class"] = "Z"
    p.write_text(json.dumps(bad), "utf-8")
    with pytest.raises(SchemaError, match=r"nan.json: invalid classified log: seconds\[1\]"):
        read_classified_log(p)


# -- ids, fingerprints, summary -------------------------------------------------------------


def test_make_log_id_is_deterministic_uuid5():
    a = make_log_id("veh-42", START, "sha256:0011")
    assert a == make_log_id("veh-42", "2024-05-01T10:00:00Z", "sha256:0011")
    assert a == make_log_id("veh-42", "2024-05-01T12:00:00+02:00", "sha256:0011")
    assert uuid.UUID(a).version == 5
    assert a != make_log_id("veh-43", START, "sha256:0011")
    assert a != make_log_id("veh-42", START + timedelta(seconds=1), "sha256:0011")
    assert a != make_log_id("veh-42", START, "sha256:0012")
    with pytest.raises(InputError, match="ISO 8601 time with a zone"):
        make_log_id("veh-42", "2024-05-01 noon", "x")


def test_vehicle_fingerprint_is_canonical():
    a = vehicle_fingerprint({"b": 1.5, "a": 2})
    assert a == vehicle_fingerprint({"a": 2, "b": 1.5})
    assert a != vehicle_fingerprint({"a": 2, "b": 1.6})
    assert len(a) == 64 and int(a, 16) >= 0


def test_summarise():
    text = summarise(make_log())
    assert "0.15 km in 0:00:10" in text
    assert "9 per-second records" in text
    # 2 of 9 seconds A, 3 B, 1 C
    assert "A 22.2 %, B 33.3 %, C 11.1 %" in text
    assert "unclassified: 3 s (gap 1 s, standstill 2 s)" in text
    assert "curves: 1 (1 left, 0 right)" in text and "tightest radius 32 m" in text
    assert "rejected frames: bad_crc 3" in text
    empty = summarise(make_log(seconds=(), curves=(), histograms=histograms_from_records(())))
    assert "no classified seconds" in empty and "curves: none" in empty


_MUTATIONS = [
    ("speed_mps", float("nan")), ("speed_mps", float("inf")), ("speed_mps", -1.0),
    ("speed_mps", True), ("speed_mps", "12.5"), ("speed_mps", None), ("speed_mps", 12),
    ("t_s", True), ("t_s", "3"), ("t_s", None), ("t_s", float("nan")), ("t_s", 10**400),
    ("distance_m", -0.5), ("distance_m", None), ("distance_m", 2),
    ("class", "Z"), ("class", "AB"), ("class", 1), ("class", "a"), ("class", None),
    ("reason", "gap"), ("reason", 3), ("curvature_1pm", -0.1), ("curvature_1pm", 0.02),
    ("curvature_1pm", float("nan")), ("curvature_1pm", False),
    ("drop", "curvature_1pm"), ("drop", "reason"), ("drop", "t_s"), ("record", "not a dict"),
    # the physical bounds and the closed record, shared by both extractors
    ("speed_mps", 120.0), ("speed_mps", 120.5), ("distance_m", 120.0), ("distance_m", 121.0),
    ("curvature_1pm", 10.0), ("curvature_1pm", 10.5), ("t_s", 6.5), ("extra", 1),
    ("extra", None), ("drop+extra", "curvature_1pm"),
    # the optional certainty keys of classified seconds are keys of a record
    ("gd_n0_m3", 2.5e-5), ("class_margin_dec", 0.125), ("gd+drop", "curvature_1pm"),
]


@pytest.mark.parametrize(("key", "value"), _MUTATIONS)
def test_the_compiled_record_extractor_agrees_with_its_python_twin(key, value,
                                                                   monkeypatch) -> None:
    # onboard/_records.c is an optional kernel; the Python path in _columns is its
    # specification: same documents accepted, same columns, same unclassified tally
    import onboard.classified_log as cl
    from fleet.testing import make_log as fleet_log

    if cl._records is None:
        pytest.skip("onboard._records is not built (no C compiler at install)")
    doc = to_json_dict(fleet_log("bike-1", 0, 120, seed=3))
    for i in (0, 7, 119):
        rec = doc["seconds"][i]
        if key == "drop":
            rec.pop(value)
        elif key == "gd+drop":  # a certainty key where curvature_1pm is left out
            rec.pop(value)
            rec["gd_n0_m3"] = 1e-5
        elif key == "drop+extra":  # as many keys as a record, one of them unknown
            rec.pop(value)
            rec["x"] = 0.0
        elif key == "extra":
            rec["x"] = value
        elif key == "record":
            doc["seconds"][i] = value
        else:
            rec[key] = value
    recs, duration = doc["seconds"], doc["duration_s"]
    compiled = cl._columns_compiled(recs, duration)
    monkeypatch.setattr(cl, "_records", None)
    python = cl._columns(recs, duration)
    assert (compiled is None) == (python is None), (key, value)
    if python is not None:
        assert compiled is not None
        for name in ("t_s", "distance_m", "speed_mps", "class_index", "curvature_1pm"):
            np.testing.assert_array_equal(getattr(compiled, name), getattr(python, name))
        assert compiled.unclassified == python.unclassified


def test_huge_integers_are_refused_not_a_crash() -> None:
    # json reads 1e400 as inf but 10**400 as an int no double holds
    from fleet.testing import make_log as fleet_log

    for where in ("t_s", "histograms.vertical.counts", "histograms.lateral.distance_m"):
        doc = to_json_dict(fleet_log("bike-1", 0, 30))
        if where == "t_s":
            doc["seconds"][3]["t_s"] = 10**400
        else:
            _, kind, key = where.split(".")
            doc["histograms"][kind][key][0][0] = 10**400
        problems = validate_classified_log(doc)
        assert problems and where.split(".")[-1] in problems[0], where


def test_the_compiled_extractor_on_valid_logs_with_unclassified_seconds() -> None:
    import onboard.classified_log as cl
    from fleet.testing import make_log as fleet_log

    if cl._records is None:
        pytest.skip("onboard._records is not built (no C compiler at install)")
    doc = to_json_dict(fleet_log("bike-1", 0, 600, seed=5))
    for i in range(0, 600, 7):  # unclassified seconds with two reasons
        doc["seconds"][i].update({"class": None, "reason": "gap" if i % 2 else "standstill"})
    cols = cl._columns_compiled(doc["seconds"], doc["duration_s"])
    assert cols is not None
    from collections import Counter

    want = Counter(r["reason"] for r in doc["seconds"] if r["class"] is None)
    assert cols.unclassified == dict(want) and want["gap"] == 43
    assert list(cols.class_index[::7]) == [-1] * len(range(0, 600, 7))


@pytest.mark.parametrize(("vehicle_id", "ok"), [
    ("bike-0042", True), ("démo 7", True), ("x" * 200, True), ("...", True),
    ("", False), ("x" * 201, False), (".", False), ("..", False), ("a/b", False),
    ("a\x00b", False), ("a\nb", False), ("a\x7fb", False), (42, False), (None, False),
])
def test_vehicle_id_rule(vehicle_id, ok) -> None:
    # the fleet's URL /v1/customers/{vehicle_id} must be able to name every accepted id
    from onboard.classified_log import vehicle_id_problem

    assert (vehicle_id_problem(vehicle_id) is None) is ok


# -- JSON text: depth before parsing, every key once (issue 15 items 2 and 4) ---------------

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_TRICKY = st.text(alphabet=st.sampled_from(list('ab:{}[]",\\\n\t\u00e9\u2028 ')), max_size=8)
_JSON = st.recursive(
    st.none() | st.booleans() | st.integers(-10**6, 10**6) | st.floats(allow_nan=False,
                                                                       allow_infinity=False)
    | _TRICKY,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(_TRICKY, inner, max_size=4),
    max_leaves=25)


def _depth_and_keys(x) -> tuple[int, int]:
    """The reference: by recursion over the parsed value."""
    if isinstance(x, dict):
        inner = [_depth_and_keys(v) for v in x.values()]
        return 1 + max((d for d, _ in inner), default=0), len(x) + sum(k for _, k in inner)
    if isinstance(x, list):
        inner = [_depth_and_keys(v) for v in x]
        return 1 + max((d for d, _ in inner), default=0), sum(k for _, k in inner)
    return 0, 0


@settings(max_examples=300, deadline=None, derandomize=True)
@given(value=_JSON, indent=st.sampled_from([None, 1]), ascii_only=st.booleans())
def test_text_shape_and_key_count_kernels_agree_with_their_twins(value, indent, ascii_only):
    import onboard.classified_log as cl

    text = json.dumps(value, indent=indent, ensure_ascii=ascii_only).encode()
    want = _depth_and_keys(value)
    parsed = json.loads(text)
    assert cl._text_shape_python(text) == want
    assert cl._key_count_python(parsed) == want[1] == _depth_and_keys(parsed)[1]
    if cl._records is not None:  # the compiled kernels, when built
        assert cl._records.text_shape(text) == want
        assert cl._records.key_count(parsed) == want[1]


def test_loads_checked_caps_depth_before_parsing_and_refuses_repeated_keys():
    from onboard.classified_log import MAX_JSON_DEPTH, loads_checked

    def never(text):
        raise AssertionError("parsed although too deep")

    ok = b"[" * MAX_JSON_DEPTH + b"]" * MAX_JSON_DEPTH
    assert loads_checked(ok, json.loads) == json.loads(ok)
    for depth in (MAX_JSON_DEPTH + 1, 1000, 100_000):
        with pytest.raises(SchemaError, match=f"nested {depth} levels deep"):
            loads_checked(b'{"a":' * depth + b"1" + b"}" * depth, never)
    for text, key in ((b'{"vehicle_id": "a", "vehicle_id": "b"}', "vehicle_id"),
                      (b'{"s": [{"t_s": 0, "x": 1, "t_s": 1}]}', "t_s"),
                      (b'{"k\\"": 1, "k\\u0022": 2}', 'k"')):  # the same key, spelt two ways
        with pytest.raises(SchemaError, match=f"key twice in one object .*{re.escape(key)}"):
            loads_checked(text, json.loads)
    # the same key in two objects is fine, and so are colons and brackets in strings
    assert loads_checked(b'[{"a": "x:{["}, {"a": 2}]', json.loads) == [{"a": "x:{["}, {"a": 2}]


def test_files_with_repeated_keys_or_deep_nesting_are_schema_errors(tmp_path):
    text = json.dumps(good_dict())
    p = tmp_path / "twice.json"
    p.write_text(text[:-1] + ', "vehicle_id": "other"}')
    with pytest.raises(SchemaError, match=r"twice\.json: the JSON gives a key twice.*vehicle_id"):
        read_classified_log(p)
    p = tmp_path / "deep.json"
    p.write_text(text.replace('"classifier": {', '"classifier": {"x": ' + "[" * 5000 + "]" * 5000
                              + ", ", 1))
    with pytest.raises(SchemaError, match=r"deep\.json: the JSON is nested 5002 levels deep"):
        read_classified_log(p)


def test_the_bounds_admit_everything_the_onboard_classifier_writes():
    # the resampler rejects samples outside LIMITS, and the curve detector's curvature
    # g tan(lean) / v^2 is largest at its slowest speed and the largest lean it is given
    from onboard.classified_log import MAX_CURVATURE_1PM, MAX_SPEED_MPS
    from onboard.curves import G_MPS2, CurveDetectorConfig
    from onboard.resample import LIMITS

    assert LIMITS["speed_mps"][1] <= MAX_SPEED_MPS
    lean = max(abs(x) for x in LIMITS["lean_rad"])
    v = CurveDetectorConfig().min_speed_mps
    assert G_MPS2 * math.tan(lean) / v**2 <= MAX_CURVATURE_1PM


def test_a_failed_write_leaves_the_old_log_and_no_temporary_file(tmp_path, monkeypatch) -> None:
    # A full disk while writing: the old log stays whole and nothing else is left.
    import os

    from onboard.errors import OutputError

    path = tmp_path / "ride.json"
    write_classified_log(path, make_log())
    before = path.read_bytes()

    def full(fd, *args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OutputError, match="No space left"):
        write_classified_log(path, make_log())
    assert path.read_bytes() == before and sorted(tmp_path.iterdir()) == [path]

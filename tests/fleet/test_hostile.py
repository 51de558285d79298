"""Hostile uploads (issue 15 items 1-4): each is refused cleanly, and afterwards the
ranking and a profile still answer 200 with every total unchanged.

:data:`LOG_CASES` and :data:`MATRIX_CASES` are catalogues by kind (physics, structure,
JSON text, media type, identity); each case runs on SQLite and PostgreSQL against a
fleet holding one customer and one matrix. :func:`state` is what must not change. The
cases of data an earlier version stored (totals that overflow, a matrix value of
1e308) are written into the database directly, as that version would have, and the
service must report them for that customer instead of failing for all.
"""

from __future__ import annotations

import copy
import gzip
import json
from collections.abc import Callable
from datetime import UTC, datetime
from typing import Any

import numpy as np
import pytest

from fleet.testing import make_log
from onboard.classified_log import to_json_dict
from onboard.damage_matrix import DamageMatrix
from onboard.damage_matrix import to_json_dict as matrix_json

from .api.test_logs import body

Doc = dict[str, Any]
MATRIX = matrix_json(DamageMatrix.from_array("fz_front_n", "vertical", np.ones((8, 12)),
                                             source="test"))


def new_log(**changes: Any) -> Doc:
    """A valid 120-second log of bike-1 that is not stored yet (with a gps object)."""
    doc = to_json_dict(make_log("bike-1", 5, 120, seed=11, gps=True))
    doc.update(changes)
    return doc


def nested(depth: int, leaf: str = "1") -> str:
    return '{"a":' * depth + leaf + "}" * depth


def text_with(doc: Doc, key: str, raw: str) -> bytes:
    """``doc`` as JSON with the value of top-level ``key`` replaced by the text ``raw``."""
    return json.dumps({**doc, key: "@@"}).replace('"@@"', raw, 1).encode()


def records(doc: Doc, **values: Any) -> Doc:
    """``doc`` with ``values`` set in its second record."""
    doc = copy.deepcopy(doc)
    doc["seconds"][1].update(values)
    return doc


def dense_seconds() -> Doc:
    """3,600 records squeezed into 4 s: counts that the seconds cannot hold."""
    doc = new_log()
    recs = [{**doc["seconds"][1], "t_s": k * 0.001} for k in range(3000)]
    from onboard.classified_log import histograms_from_records, second_from_json

    hist = histograms_from_records([second_from_json(r) for r in recs])
    return {**doc, "seconds": recs, "duration_s": 4.0, "curves": [],
            "distance_m": sum(r["distance_m"] for r in recs),
            "unclassified_seconds": {},
            "histograms": {"vertical": hist.vertical.to_json(), "lateral": hist.lateral.to_json()}}


def twice(doc: Doc, key: str, first: Any) -> bytes:
    """``doc`` as JSON with top-level ``key`` given twice: ``first``, then its own value."""
    text = json.dumps(doc)
    return ("{" + json.dumps(key) + ": " + json.dumps(first) + ", " + text[1:]).encode()


JSON = "application/json"
# (kind, name, body, Content-Type, status); the vehicle token of bike-1 posts every body
LOG_CASES: list[tuple[str, str, Callable[[], bytes], str, int]] = [
    ("physics", "duration and distance 1.7e308 (issue 15 item 1)",
     lambda: body_of(new_log(duration_s=1.7e308, distance_m=1.7e308)), JSON, 422),
    ("physics", "duration of ten days", lambda: body_of(new_log(duration_s=864000.0)), JSON, 422),
    ("physics", "average speed 500 m/s",
     lambda: body_of(new_log(distance_m=60000.0)), JSON, 422),
    ("physics", "a second at 200 m/s", lambda: body_of(records(new_log(), speed_mps=200.0)),
     JSON, 422),
    ("physics", "a second of 1e300 m", lambda: body_of(records(new_log(), distance_m=1e300)),
     JSON, 422),
    ("physics", "curvature 1e300 1/m", lambda: body_of(records(new_log(), curvature_1pm=1e300)),
     JSON, 422),
    ("physics", "3,000 records in 4 s", lambda: body_of(dense_seconds()), JSON, 422),
    ("physics", "rejected frames 1e18", lambda: body_of(new_log(rejected_frames={"crc": 10**18})),
     JSON, 422),
    ("physics", "a curve of 1e300 m", lambda: body_of(curve(length_m=1e300)), JSON, 422),
    ("physics", "1,000 copies of a curve", lambda: body_of(new_log(
        curves=new_log()["curves"] * 1000)), JSON, 422),
    ("physics", "t_s 10**30 (an int beyond the doubles' integers)",
     lambda: body_of(records(new_log(), t_s=10**30)), JSON, 422),
    ("structure", "classifier nested 1,000 deep (issue 15 item 2)",
     lambda: text_with(new_log(), "classifier", nested(1000)), JSON, 422),
    ("structure", "vehicle_model nested 1,000 deep",
     lambda: text_with(new_log(), "vehicle_model", nested(999, '{"name": "x"}')), JSON, 422),
    ("structure", "gps nested 1,000 deep", lambda: text_with(new_log(), "gps", nested(1000)),
     JSON, 422),
    ("structure", "gps nested 100,000 deep", lambda: text_with(new_log(), "gps", nested(100_000)),
     JSON, 422),
    ("structure", "gps nested 33 deep", lambda: text_with(new_log(), "gps", nested(32)),
     JSON, 422),
    ("structure", "an unknown 2 MB top-level key (issue 15 item 4)",
     lambda: body_of(new_log(junk="x" * 2_000_000)), JSON, 422),
    ("structure", "an unknown key in a record", lambda: body_of(records(new_log(), x="y" * 1000)),
     JSON, 422),
    ("structure", "an unknown key in a curve", lambda: body_of(curve(x=1)), JSON, 422),
    ("structure", "an unknown key in a histogram",
     lambda: body_of(histogram(extra=[1] * 1000)), JSON, 422),
    ("structure", "classifier of 1 MB", lambda: body_of(new_log(classifier={"x": "y" * 10**6})),
     JSON, 422),
    ("duplicate", "vehicle_id twice, the token's one last",
     lambda: twice(new_log(), "vehicle_id", "bike-2"), JSON, 422),
    ("duplicate", "vehicle_id twice, the token's one first",
     lambda: twice(new_log(vehicle_id="bike-2"), "vehicle_id", "bike-1"), JSON, 422),
    ("duplicate", "log_id twice", lambda: twice(new_log(), "log_id", "other"), JSON, 422),
    ("duplicate", "a key twice in a record", lambda: body_of(new_log()).replace(
        b'"t_s":', b'"t_s":0,"t_s":', 1), JSON, 422),
    ("media", "text/plain", lambda: body_of(new_log()), "text/plain", 415),
    ("media", "no Content-Type", lambda: body_of(new_log()), "", 415),
    ("media", "a form", lambda: body_of(new_log()), "application/x-www-form-urlencoded", 415),
    ("media", "JSON in latin-1", lambda: body_of(new_log()), "application/json; charset=latin-1",
     415),
    ("text", "NaN", lambda: body_of(new_log()).replace(b'"duration_s":120.0',
                                                      b'"duration_s":NaN'), JSON, 422),
    ("text", "1e400", lambda: body_of(new_log()).replace(b'"duration_s":120.0',
                                                        b'"duration_s":1e400'), JSON, 422),
    ("text", "truncated", lambda: body_of(new_log())[:-10], JSON, 422),
    ("text", "not UTF-8", lambda: b"\xff\xfe" + body_of(new_log()), JSON, 422),
    ("text", "empty", lambda: b"", JSON, 422),
    ("text", "an array", lambda: b"[" + body_of(new_log()) + b"]", JSON, 422),
    ("identity", "vehicle_id '..'", lambda: body_of(new_log(vehicle_id="..")), JSON, 422),
    ("identity", "vehicle_id with a newline", lambda: body_of(new_log(vehicle_id="bike-1\n")),
     JSON, 422),
]


def body_of(doc: Doc) -> bytes:
    return json.dumps(doc, separators=(",", ":")).encode()


def curve(**values: Any) -> Doc:
    doc = new_log()
    doc["curves"][0].update(values)
    return doc


def histogram(**values: Any) -> Doc:
    doc = new_log()
    doc["histograms"]["vertical"].update(values)
    return doc


def state(client, tokens) -> Any:
    """What a hostile upload must not change, read through the API; also checks that the
    ranking and every customer's profile answer 200."""
    r = client.get("/v1/ranking?load=fz_front_n", headers=tokens.analyst)
    assert r.status_code == 200, r.text
    customers = client.get("/v1/customers", headers=tokens.analyst)
    assert customers.status_code == 200, customers.text
    out: dict[str, Any] = {"ranking": r.json()}
    for c in customers.json()["customers"]:
        detail = client.get(f"/v1/customers/{c['vehicle_id']}", headers=tokens.analyst)
        profile = client.get(f"/v1/customers/{c['vehicle_id']}/profile", headers=tokens.analyst)
        assert detail.status_code == 200 and profile.status_code == 200, profile.text
        out[c["vehicle_id"]] = (detail.json(), profile.json()["totals"])
    matrices = client.get("/v1/damage-matrices", headers=tokens.analyst)
    assert matrices.status_code == 200
    out["matrices"] = matrices.json()
    return out


@pytest.fixture
def seeded(client, tokens):
    assert client.post("/v1/logs", content=body(make_log("bike-1", 0, 300)),
                       headers={**tokens.bike1, "Content-Type": JSON}).status_code == 201
    assert client.put("/v1/damage-matrices/fz_front_n", json=MATRIX,
                      headers=tokens.admin).status_code == 201
    return client, tokens


@pytest.mark.parametrize(("kind", "name", "make", "content_type", "status"), LOG_CASES,
                         ids=[f"{k}: {n}" for k, n, *_ in LOG_CASES])
def test_hostile_logs_are_refused_and_change_nothing(seeded, kind, name, make, content_type,
                                                     status) -> None:
    client, tokens = seeded
    before = state(client, tokens)
    headers = {**tokens.bike1, **({"Content-Type": content_type} if content_type else {})}
    r = client.post("/v1/logs", content=make(), headers=headers)
    assert r.status_code == status, r.text[:500]
    assert r.json()["error"] and r.json()["message"]
    assert state(client, tokens) == before


def test_the_valid_log_of_the_cases_is_accepted(seeded) -> None:
    # the cases are refused for what they change, not because new_log() is invalid
    client, tokens = seeded
    r = client.post("/v1/logs", content=body_of(new_log()),
                    headers={**tokens.bike1, "Content-Type": JSON})
    assert r.status_code == 201, r.text
    for content_type in ("application/json; charset=utf-8", "application/vnd.x+json"):
        r = client.post("/v1/logs", content=body_of(new_log()),
                        headers={**tokens.bike1, "Content-Type": content_type})
        assert r.status_code == 200, r.text
    deep = gzip.compress(text_with(new_log(), "gps", nested(1000)))
    r = client.post("/v1/logs", content=deep, headers={
        **tokens.bike1, "Content-Type": JSON, "Content-Encoding": "gzip"})
    assert r.status_code == 422 and "nested 1001 levels deep" in r.json()["message"]


def _matrix_text(doc: Doc) -> bytes:
    return json.dumps(doc).encode()


def _values(x: Any) -> Doc:
    doc = copy.deepcopy(MATRIX)
    doc["values"][2][3] = x
    return doc


MATRIX_CASES: list[tuple[str, str, Callable[[], bytes], dict[str, str], int]] = [
    ("bounds", "a value of 1e308 (issue 15 item 3)", lambda: _matrix_text(_values(1e308)),
     {}, 422),
    ("bounds", "a value just above 1e100", lambda: _matrix_text(_values(1.0000001e100)), {}, 422),
    ("bounds", "a negative value", lambda: _matrix_text(_values(-1.0)), {}, 422),
    ("text", "NaN", lambda: _matrix_text(MATRIX).replace(b"1.0", b"NaN", 1), {}, 422),
    ("structure", "values nested 1,000 deep", lambda: _matrix_text({**MATRIX, "values": "@@"})
     .replace(b'"@@"', ("[" * 1000 + "]" * 1000).encode()), {}, 422),
    ("structure", "an unknown key nested 100,000 deep", lambda: _matrix_text({
        **MATRIX, "x": "@@"}).replace(b'"@@"', nested(100_000).encode()), {}, 422),
    ("structure", "an unknown key", lambda: _matrix_text({**MATRIX, "x": 1}), {}, 422),
    ("duplicate", "statistic twice", lambda: twice(MATRIX, "statistic", "max"), {}, 422),
    ("duplicate", "load twice", lambda: twice(MATRIX, "load", "fz_rear_n"), {}, 422),
    ("media", "text/plain", lambda: _matrix_text(MATRIX), {"Content-Type": "text/plain"}, 415),
    ("media", "gzip", lambda: gzip.compress(_matrix_text(MATRIX)),
     {"Content-Encoding": "gzip"}, 415),
]


@pytest.mark.parametrize(("kind", "name", "make", "headers", "status"), MATRIX_CASES,
                         ids=[f"{k}: {n}" for k, n, *_ in MATRIX_CASES])
def test_hostile_matrices_are_refused_and_change_nothing(seeded, kind, name, make, headers,
                                                         status) -> None:
    client, tokens = seeded
    before = state(client, tokens)
    r = client.put("/v1/damage-matrices/fz_front_n", content=make(),
                   headers={**tokens.admin, "Content-Type": JSON, **headers})
    assert r.status_code == status, r.text[:500]
    assert state(client, tokens) == before


def test_matrix_values_up_to_the_bound_keep_every_score_finite(seeded, database) -> None:
    client, tokens = seeded
    top = matrix_json(DamageMatrix.from_array("fz_front_n", "vertical",
                                              np.full((8, 12), 1e100), statistic="max"))
    r = client.put("/v1/damage-matrices/fz_front_n", json=top, headers=tokens.admin)
    assert r.status_code == 201, r.text
    doc = client.get("/v1/ranking?load=fz_front_n&statistic=max&per_1000_km=true",
                     headers=tokens.analyst).json()
    (c,) = doc["customers"]
    assert c["damage_score"] is not None and "problem" not in c
    # the same through the command-line import, which uses the same check
    from fleet.errors import InvalidDocument
    from fleet.services.matrices import put_matrix

    with pytest.raises(InvalidDocument) as err:
        put_matrix(database, "fz_front_n", _values(1e308))
    assert any("values[2][3]" in p and "1e+100" in p for p in err.value.problems)


# -- data an earlier version stored --------------------------------------------------------


def _store_as_before(database, doc: Doc) -> None:
    """Store a log the way the previous version did: its checks had no physical bounds."""
    import fleet.services.ingest as ingest
    from fleet.services.auth import authenticate, create_token

    admin = authenticate(database, create_token(database, "admin").token)
    checks = ingest.validate_classified_log
    ingest.validate_classified_log = lambda d: []  # type: ignore[assignment]
    try:
        ingest.ingest_log(database, body_of(doc), admin)
    finally:
        ingest.validate_classified_log = checks  # type: ignore[assignment]


def test_totals_that_overflow_are_reported_for_that_customer_only(seeded, database,
                                                                   tmp_path, capsys) -> None:
    # issue 15 item 1: two logs of 1.7e308 s and m made the ranking 500 for the whole fleet
    client, tokens = seeded
    for k in (1, 2):
        doc = to_json_dict(make_log("poisoned", k, 30))
        _store_as_before(database, {**doc, "duration_s": 1.7e308, "distance_m": 1.7e308})
    r = client.get("/v1/ranking?load=fz_front_n", headers=tokens.analyst)
    assert r.status_code == 200, r.text
    by_id = {c["vehicle_id"]: c for c in r.json()["customers"]}
    assert by_id["poisoned"]["distance_m"] is None and "not a finite" in by_id["poisoned"][
        "problem"]
    assert by_id["bike-1"]["distance_m"] > 0 and "problem" not in by_id["bike-1"]
    listed = client.get("/v1/customers", headers=tokens.analyst)
    assert listed.status_code == 200
    assert {c["vehicle_id"]: c["duration_s"] for c in listed.json()["customers"]}[
        "poisoned"] is None
    r = client.get("/v1/customers/poisoned/profile", headers=tokens.analyst)
    assert r.status_code == 409 and "erase it" in r.json()["message"]
    assert client.get("/v1/customers/bike-1/profile", headers=tokens.analyst).status_code == 200
    if database.dialect == "sqlite":  # the command line on the same database
        from motoprofile.cli import main

        url = database.url.render_as_string(hide_password=False)
        assert main(["fleet", "rank", "--load", "fz_front_n", "--json", "--database", url]) == 0
        doc = json.loads(capsys.readouterr().out)
        assert {c["vehicle_id"] for c in doc["customers"]} == {"bike-1", "poisoned"}
        for action in (["list", "--json"], ["show", "poisoned"]):
            assert main(["fleet", "customers", *action, "--database", url]) == 0
            shown = json.loads(capsys.readouterr().out)
            poisoned = (shown if action[0] == "show" else
                        {c["vehicle_id"]: c for c in shown["customers"]}["poisoned"])
            assert poisoned["duration_s"] is None and poisoned["distance_m"] is None
        out = tmp_path / "poisoned.json"
        assert main(["fleet", "customers", "profile", "poisoned", "-o", str(out),
                     "--database", url]) == 2
        err = capsys.readouterr().err
        assert "erase it" in err and err.count("\n") == 1 and not out.exists()


def test_a_stored_matrix_value_of_1e308_is_a_non_finite_score_not_a_500(seeded,
                                                                        database) -> None:
    # issue 15 item 3: such a matrix was accepted, then every ranking with it answered 500
    client, tokens = seeded
    from fleet.repositories import matrices as repo

    values = [[1e308] * 12 for _ in range(8)]
    doc = {**MATRIX, "values": values, "statistic": "max"}
    with database.write_session() as s:  # as the earlier version stored it
        repo.insert(s, "fz_front_n", "max", 1, "vertical", json.dumps(doc), datetime.now(UTC))
    r = client.get("/v1/ranking?load=fz_front_n&statistic=max", headers=tokens.analyst)
    assert r.status_code == 200, r.text
    (c,) = r.json()["customers"]
    assert c["damage_score"] is None and "damage score" in c["problem"]
    assert r.json()["design_relevant"]["damage_score"] is None
    # the median series ranks as before
    r = client.get("/v1/ranking?load=fz_front_n", headers=tokens.analyst)
    assert r.json()["customers"][0]["damage_score"] > 0


def test_a_log_that_would_overflow_the_customers_totals_is_refused(seeded, database) -> None:
    client, tokens = seeded
    from fleet import cells
    from fleet.repositories import customers as repo

    with database.write_session() as s:  # a customer with 136 years in every cell
        row = repo.by_vehicle(s, "bike-1")
        n, d = cells.decode(row.cells)
        row.cells = cells.encode(np.full_like(n, cells.MAX_COUNT_S), d)
    before = state(client, tokens)
    r = client.post("/v1/logs", content=body_of(new_log()),
                    headers={**tokens.bike1, "Content-Type": JSON})
    assert r.status_code == 409 and "136 years" in r.json()["message"]
    assert state(client, tokens) == before

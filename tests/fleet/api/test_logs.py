"""POST /v1/logs: idempotency, aggregates in the same transaction, security, limits."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fleet.testing import make_log
from onboard.classified_log import to_json_dict
from onboard.histograms import HistogramTable

from ..conftest import make_client


def body(log) -> bytes:
    return json.dumps(to_json_dict(log), separators=(",", ":")).encode()


def post(client, log_or_body, headers):
    data = log_or_body if isinstance(log_or_body, bytes) else body(log_or_body)
    return client.post("/v1/logs", content=data,
                       headers={**headers, "Content-Type": "application/json"})


def test_idempotent_by_log_id(client, tokens) -> None:
    log = make_log("bike-1", 0, 120)
    r1 = post(client, log, tokens.bike1)
    assert r1.status_code == 201 and r1.json()["status"] == "created"
    r2 = post(client, log, tokens.bike1)
    assert r2.status_code == 200 and r2.json() == {**r1.json(), "status": "unchanged"}
    # the same document spelled differently (indented, keys reordered) is the same log
    doc = to_json_dict(log)
    spelled = json.dumps(dict(reversed(list(doc.items()))), indent=1).encode()
    assert post(client, spelled, tokens.bike1).status_code == 200
    other = {**doc, "software": "motoprofile 9.9"}
    r3 = post(client, json.dumps(other).encode(), tokens.bike1)
    assert r3.status_code == 409 and r3.json()["error"] == "conflict"
    c = client.get("/v1/customers/bike-1", headers=tokens.analyst).json()
    assert c["logs"] == 1 and c["records"] == 120  # never doubled
    assert c["duration_s"] == log.duration_s
    assert c["distance_m"] == pytest.approx(log.distance_m, rel=1e-12)
    assert c["histograms"]["vertical"]["counts"] == [list(r) for r in
                                                     log.histograms.vertical.counts_s]


def test_aggregates_are_the_sum_of_the_logs(client, tokens) -> None:
    logs = [make_log("bike-1", i, 200 + 50 * i) for i in range(4)]
    for log in logs:
        assert post(client, log, tokens.bike1).status_code == 201
    c = client.get("/v1/customers/bike-1", headers=tokens.analyst).json()
    for kind in ("vertical", "lateral"):
        want = HistogramTable.total((getattr(g.histograms, kind) for g in logs), kind)
        got = c["histograms"][kind]
        assert got["counts"] == want.to_json()["counts"]
        np.testing.assert_allclose(got["distance_m"], want.to_json()["distance_m"], rtol=1e-12)
        assert got["above_top_speed_s"] == want.above_top_speed_s
    assert c["logs"] == 4 and c["records"] == sum(len(g.seconds) for g in logs)
    assert c["first_start_time"] == "2026-05-01T08:00:00Z"
    assert c["last_start_time"] == "2026-05-01T11:00:00Z"


def test_security(client, tokens) -> None:
    log = make_log("bike-1", 0, 30)
    r = post(client, log, {})
    assert r.status_code == 401 and r.headers["www-authenticate"] == "Bearer"
    assert post(client, log, {"Authorization": "Bearer mpf_not-a-token"}).status_code == 401
    r = post(client, log, tokens.bike2)
    assert r.status_code == 403 and "bike-2" in r.json()["message"]
    assert post(client, log, tokens.analyst).status_code == 403
    assert client.get("/v1/ranking?load=x", headers=tokens.bike1).status_code == 403
    assert client.get("/v1/customers", headers=tokens.bike1).status_code == 403
    assert client.get("/v1/customers", headers={}).status_code == 401
    assert post(client, log, tokens.admin).status_code == 201  # admins post for any vehicle


def test_malformed_and_invalid_bodies(client, tokens) -> None:
    r = post(client, b'{"schema": "motoprofile.classified-log/1", ', tokens.bike1)
    assert r.status_code == 422 and "not valid JSON" in r.json()["message"]
    assert post(client, b"\xff\xfe", tokens.bike1).status_code == 422
    assert post(client, b'{"a": NaN}', tokens.bike1).status_code == 422
    doc = to_json_dict(make_log("bike-1", 0, 30))
    doc["seconds"][3]["class"] = "Z"
    doc["duration_s"] = -1
    r = post(client, json.dumps(doc).encode(), tokens.bike1)
    assert r.status_code == 422
    assert any("seconds[3].class" in p for p in r.json()["problems"])
    assert any("duration_s" in p for p in r.json()["problems"])
    r = post(client, json.dumps({**doc, "schema": "motoprofile.classified-log/7"}).encode(),
             tokens.bike1)
    assert r.status_code == 422 and "upgrade motoprofile" in r.json()["problems"][0]


def test_oversize_body_413(database, tokens) -> None:
    with make_client(database, upload_max_bytes=4096) as c:
        r = post(c, make_log("bike-1", 0, 300), tokens.bike1)
        assert r.status_code == 413 and r.json()["error"] == "payload_too_large"

        def chunks():  # no Content-Length: counted as it arrives
            yield b" " * 3000
            yield b" " * 3000

        r = c.post("/v1/logs", content=chunks(),
                   headers={**tokens.bike1, "Content-Type": "application/json"})
        assert r.status_code == 413


def test_rate_limit_429_with_retry_after(database, tokens) -> None:
    with make_client(database, rate_limit_per_s=0.01, rate_limit_burst=2) as c:
        h = tokens.analyst
        assert [c.get("/v1/customers", headers=h).status_code for _ in range(2)] == [200, 200]
        r = c.get("/v1/customers", headers=h)
        assert r.status_code == 429 and int(r.headers["retry-after"]) >= 1
        assert c.get("/v1/customers", headers=tokens.admin).status_code == 200  # per token


def test_gps_is_dropped_unless_configured(database, tokens) -> None:
    log = make_log("bike-1", 0, 40, gps=True)
    with make_client(database) as c:
        assert post(c, log, tokens.bike1).status_code == 201
        assert post(c, log, tokens.bike1).status_code == 200
    from fleet.repositories import logs as repo
    from fleet.services.ingest import decode_document

    with database.session() as s:
        stored = decode_document(repo.by_log_id(s, log.log_id).document)
    assert "gps" not in stored and stored["seconds"] == to_json_dict(log)["seconds"]
    log2 = make_log("bike-1", 1, 40, gps=True)
    with make_client(database, store_gps=True) as c:
        assert post(c, log2, tokens.bike1).status_code == 201
    with database.session() as s:
        assert "gps" in decode_document(repo.by_log_id(s, log2.log_id).document)


def test_no_stack_trace_in_500(database, tokens) -> None:
    from fleet.api import deps

    with make_client(database) as c:
        def broken() -> None:
            raise RuntimeError("secret internals /etc/passwd")

        c.app.dependency_overrides[deps.get_settings] = broken
        r = post(c, make_log("bike-1", 0, 30), tokens.bike1)
        assert r.status_code == 500
        assert r.json()["error"] == "internal" and "secret" not in r.text
        assert "Traceback" not in r.text


@pytest.mark.parametrize(("vehicle_id", "why"), [
    ("fleet/7", "'/'"),  # /v1/customers/a%2Fb: ASGI decodes %2F before routing
    (".", "path segment"), ("..", "path segment"),  # /v1/customers/.. is /v1
    ("bike\n7", "control characters"), ("bike\x007", "control characters"),
])
def test_vehicle_ids_no_url_can_name_are_refused(client, tokens, vehicle_id, why) -> None:
    doc = to_json_dict(make_log("bike-1", 0, 30))  # the writer refuses such ids too
    r = post(client, json.dumps({**doc, "vehicle_id": vehicle_id}).encode(), tokens.admin)
    assert r.status_code == 422
    assert any(p.startswith("vehicle_id:") and why in p for p in r.json()["problems"]), r.json()
    assert client.get("/v1/customers", headers=tokens.analyst).json()["customers"] == []


def post_gzip(client, data: bytes, headers, encoding: str = "gzip"):
    return client.post("/v1/logs", content=data, headers={
        **headers, "Content-Type": "application/json", "Content-Encoding": encoding})


def test_gzip_bodies_are_the_same_log(client, tokens, database) -> None:
    import gzip

    from fleet.repositories import logs as repo
    from fleet.services.ingest import decode_document

    log = make_log("bike-1", 0, 300)
    raw = body(log)
    r = post_gzip(client, gzip.compress(raw), tokens.bike1)
    assert r.status_code == 201, r.text
    # the same JSON again, uncompressed or compressed otherwise: already stored
    assert post(client, raw, tokens.bike1).status_code == 200
    assert post_gzip(client, gzip.compress(raw, compresslevel=1), tokens.bike1).status_code == 200
    with database.session() as s:
        row = repo.by_log_id(s, log.log_id)
        assert row.document[:2] == b"\x1f\x8b"  # stored as it came, not compressed again
        assert decode_document(row.document) == json.loads(raw)
    c = client.get("/v1/customers/bike-1", headers=tokens.analyst).json()
    assert c["logs"] == 1 and c["records"] == 300
    # other content under the same id is still a conflict
    doc = json.loads(raw)
    doc["software"] = "something else"
    other = json.dumps(doc).encode()
    assert post_gzip(client, gzip.compress(other), tokens.bike1).status_code == 409


def test_bad_gzip_bodies(database, tokens) -> None:
    import gzip

    with make_client(database, upload_max_bytes=64 * 1024) as c:
        raw = body(make_log("bike-1", 0, 60))
        r = post_gzip(c, raw, tokens.bike1)  # says gzip, is not
        assert r.status_code == 422 and "not gzip" in r.json()["message"]
        r = post_gzip(c, gzip.compress(raw)[:-20], tokens.bike1)
        assert r.status_code == 422 and "truncated" in r.json()["message"]
        bomb = gzip.compress(b" " * (10 * 2**20))  # 10 kB that inflate to 10 MiB
        assert len(bomb) < 64 * 1024
        r = post_gzip(c, bomb, tokens.bike1)
        assert r.status_code == 413 and "inflates" in r.json()["message"]
        r = post_gzip(c, raw, tokens.bike1, encoding="br")
        assert r.status_code == 415 and "gzip" in r.json()["message"]
        assert c.get("/v1/customers", headers=tokens.analyst).json()["customers"] == []

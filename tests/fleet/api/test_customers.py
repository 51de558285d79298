"""GET /v1/customers, /v1/customers/{id} and the profile replay reads."""

from __future__ import annotations

from fleet.testing import make_log
from onboard.customer_profile import profile_from_logs, to_json_dict

from .test_logs import post


def test_list_pages_and_detail(client, tokens) -> None:
    for i, v in enumerate(["bike-3", "bike-1", "bike-2"]):
        assert post(client, make_log(v, i, 30), tokens.admin).status_code == 201
    r = client.get("/v1/customers?limit=2", headers=tokens.analyst).json()
    assert [c["vehicle_id"] for c in r["customers"]] == ["bike-1", "bike-2"]
    assert r["next_after"] == "bike-2"
    r2 = client.get("/v1/customers?limit=2&after=bike-2", headers=tokens.analyst).json()
    assert [c["vehicle_id"] for c in r2["customers"]] == ["bike-3"] and r2["next_after"] is None
    assert client.get("/v1/customers/bike-9", headers=tokens.analyst).status_code == 404
    assert client.get("/v1/customers/bike-9/profile", headers=tokens.analyst).status_code == 404


def test_profile_is_the_onboard_document(client, tokens) -> None:
    logs = [make_log("bike-1", i, 100 + 30 * i) for i in (2, 0, 1)]  # posted out of order
    for log in logs:
        assert post(client, log, tokens.bike1).status_code == 201
    r = client.get("/v1/customers/bike-1/profile", headers=tokens.analyst)
    assert r.status_code == 200
    assert r.json() == to_json_dict(profile_from_logs("bike-1", logs))
    assert [x["log_id"] for x in r.json()["logs"]] == [g.log_id for g in sorted(
        logs, key=lambda g: g.start_time)]

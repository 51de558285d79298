"""Erasure: DELETE /v1/logs/{log_id} and DELETE /v1/customers/{vehicle_id} (admin) and the CLI.

"Exact" is tested literally: after an erasure a customer's stored aggregate (totals,
start times, histogram cells as stored bytes) equals, bit for bit, that of another
database into which only the remaining logs were posted, in the same order; rankings
equal that database's. Every case runs on SQLite and PostgreSQL; the concurrent one
deletes while 8 clients post logs of the same customers, and another worker's
ranking cache (a second Database, as in a second process) must follow.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from datetime import UTC
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest
from sqlalchemy import select

from fleet import cells
from fleet.db.engine import Database
from fleet.db.migrate import upgrade
from fleet.db.models import CustomerRow
from fleet.repositories import customers as customer_repo
from fleet.repositories import logs as log_repo
from fleet.services.auth import Principal, create_token
from fleet.services.erasure import ERASED_PREFIX, aggregate_of, delete_customer, delete_log
from fleet.services.ingest import decode_document, ingest_log
from fleet.services.matrices import put_matrix
from fleet.services.ranking import rank_customers
from fleet.settings import Settings
from fleet.testing import make_log, serve_in_thread
from onboard.classified_log import ClassifiedLog, to_json_dict
from onboard.damage_matrix import DamageMatrix
from onboard.damage_matrix import to_json_dict as matrix_json

from ...onboard.test_damage_matrix import TABLE_4_6
from ..api.test_logs import body, post
from ..conftest import make_client, make_database

ADMIN = Principal(0, "admin", None)
MATRIX = DamageMatrix.from_array("fz_front_n", "vertical", TABLE_4_6, source="thesis Table 4.6")


def aggregate(db: Database, vehicle_id: str) -> dict[str, Any]:
    """The stored aggregate columns of a customer, times in UTC (SQLite's are naive)."""
    with db.session() as s:
        row = customer_repo.by_vehicle(s, vehicle_id)
        assert row is not None
        out = {k: getattr(row, k) for k in customer_repo.EMPTY_AGGREGATE}
    for k in ("first_start_time", "last_start_time"):
        if out[k] is not None:
            out[k] = out[k].replace(tzinfo=UTC) if out[k].tzinfo is None else out[k]
    out["cells"] = bytes(out["cells"])
    return out


def reference(tmp_path: Path, logs: Sequence[ClassifiedLog]) -> Database:
    """A fresh SQLite database into which ``logs`` were posted in this order."""
    db = Database(Settings(database_url=f"sqlite:///{tmp_path}/reference-{len(logs)}.sqlite3"))
    upgrade(db)
    for log in logs:
        assert ingest_log(db, body(log), ADMIN).created
    return db


def scores(db: Database) -> dict[str, float]:
    (r,) = rank_customers(db, ["fz_front_n"], 50)
    return {c.vehicle_id: c.damage_score for c in r.customers}


def test_deleting_a_log_leaves_the_aggregate_of_a_database_without_it(
        client, tokens, database, tmp_path: Path) -> None:
    logs = [make_log("bike-1", i, 300 + 70 * i, seed=i) for i in range(5)]
    other = [make_log("bike-2", i, 200, seed=10 + i) for i in range(2)]
    for log in logs + other:
        assert post(client, log, tokens.admin).status_code == 201
    put_matrix(database, "fz_front_n", matrix_json(MATRIX))
    before = scores(database)  # warms this process's ranking cache
    r = client.delete(f"/v1/logs/{logs[2].log_id}", headers=tokens.admin)
    assert r.status_code == 200, r.text
    assert r.json() == {"vehicle_id": "bike-1", "deleted_logs": 1,
                        "log_ids": [logs[2].log_id], "logs_left": 4}
    kept = [g for k, g in enumerate(logs) if k != 2]
    ref = reference(tmp_path, kept + other)
    put_matrix(ref, "fz_front_n", matrix_json(MATRIX))
    assert aggregate(database, "bike-1") == aggregate(ref, "bike-1")  # bit for bit
    after = scores(database)  # from the cache, refreshed incrementally
    assert after == scores(ref) and after["bike-1"] < before["bike-1"]
    assert after["bike-2"] == before["bike-2"]
    detail = client.get("/v1/customers/bike-1", headers=tokens.analyst).json()
    assert detail["logs"] == 4 and detail["records"] == sum(len(g.seconds) for g in kept)
    profile = client.get("/v1/customers/bike-1/profile", headers=tokens.analyst).json()
    assert [x["log_id"] for x in profile["logs"]] == [g.log_id for g in kept]
    assert client.delete(f"/v1/logs/{logs[2].log_id}", headers=tokens.admin).status_code == 404
    # posted again later: a new upload, counted again (now the newest of bike-1's logs)
    assert post(client, logs[2], tokens.bike1).status_code == 201
    again = reference(tmp_path, [*kept, logs[2]])
    assert aggregate(database, "bike-1") == aggregate(again, "bike-1")
    ref.dispose()
    again.dispose()


def test_erasing_a_customer_keeps_no_trace_but_the_empty_row(client, tokens, database) -> None:
    for i in range(3):
        assert post(client, make_log("bike-2", i, 120), tokens.bike2).status_code == 201
    assert post(client, make_log("bike-1", 0, 100), tokens.bike1).status_code == 201
    put_matrix(database, "fz_front_n", matrix_json(MATRIX))
    assert set(scores(database)) == {"bike-1", "bike-2"}
    r = client.delete("/v1/customers/bike-2", headers=tokens.admin)
    assert r.status_code == 200 and r.json()["deleted_logs"] == 3 and r.json()["logs_left"] == 0
    assert client.get("/v1/customers/bike-2", headers=tokens.analyst).status_code == 404
    listed = client.get("/v1/customers", headers=tokens.analyst).json()["customers"]
    assert [c["vehicle_id"] for c in listed] == ["bike-1"]
    assert set(scores(database)) == {"bike-1"}
    ranking = client.get("/v1/ranking", params={"load": "fz_front_n"},
                         headers=tokens.analyst).json()
    assert ranking["customer_count"] == 1
    with database.session() as s:
        names = [r.vehicle_id for r in customer_repo.list_page(s, 100, None)]
        raw = list(s.scalars(select(CustomerRow.vehicle_id)))
        assert log_repo.count(s) == 1
    assert names == ["bike-1"] and "bike-2" not in raw
    assert any(v.startswith(ERASED_PREFIX) for v in raw)
    assert client.delete("/v1/customers/bike-2", headers=tokens.admin).status_code == 404
    # the vehicle's token still works (revoking it is a separate decision): a new customer
    assert post(client, make_log("bike-2", 7, 60), tokens.bike2).status_code == 201
    assert client.get("/v1/customers/bike-2", headers=tokens.analyst).json()["logs"] == 1


def test_deleting_the_last_log_erases_the_pseudonym(client, tokens, database) -> None:
    log = make_log("bike-1", 0, 60)
    assert post(client, log, tokens.bike1).status_code == 201
    r = client.delete(f"/v1/logs/{log.log_id}", headers=tokens.admin)
    assert r.status_code == 200 and r.json()["logs_left"] == 0
    with database.session() as s:
        assert customer_repo.by_vehicle(s, "bike-1") is None
    assert client.get("/v1/customers/bike-1", headers=tokens.analyst).status_code == 404


def test_only_admins_erase(client, tokens) -> None:
    log = make_log("bike-1", 0, 60)
    assert post(client, log, tokens.bike1).status_code == 201
    for who, status in ((tokens.analyst, 403), (tokens.bike1, 403), ({}, 401)):
        assert client.delete(f"/v1/logs/{log.log_id}", headers=who).status_code == status
        assert client.delete("/v1/customers/bike-1", headers=who).status_code == status
    assert client.get("/v1/customers/bike-1", headers=tokens.analyst).json()["logs"] == 1
    for path in ("/v1/logs/nope", "/v1/customers/nope", f"/v1/customers/{ERASED_PREFIX}1"):
        assert client.delete(path, headers=tokens.admin).status_code == 404


def test_a_log_id_with_a_slash_can_be_deleted(client, tokens) -> None:
    doc = to_json_dict(make_log("bike-1", 0, 60))
    doc["log_id"] = "garage/2026-05-01/ride 1"
    assert post(client, json.dumps(doc).encode(), tokens.bike1).status_code == 201
    r = client.delete("/v1/logs/garage%2F2026-05-01%2Fride%201", headers=tokens.admin)
    assert r.status_code == 200 and r.json()["log_ids"] == ["garage/2026-05-01/ride 1"]


def test_the_recomputed_aggregate_is_the_one_ingest_built(database) -> None:
    # the fold of erasure.aggregate_of and ingest's incremental update are one arithmetic
    for i in range(6):
        ingest_log(database, body(make_log("bike-1", 5 - i, 100 + 37 * i, seed=i)), ADMIN)
    with database.session() as s:
        row = customer_repo.by_vehicle(s, "bike-1")
        summed = aggregate_of(log_repo.summaries_of_customer(s, row.id))
    stored = aggregate(database, "bike-1")
    assert {k: (v.astimezone(UTC) if hasattr(v, "astimezone") else v)
            for k, v in summed.items()} == stored


def test_another_worker_ranks_without_the_erased_data(backend, tmp_path: Path, request) -> None:
    # two Database objects on one database are two workers: each has its own ranking cache
    db_a = make_database(backend, tmp_path, request)
    db_b = Database(db_a.settings)
    logs = {v: [make_log(v, i, 150 + 40 * i, seed=i) for i in range(3)]
            for v in ("bike-1", "bike-2", "bike-3")}
    for own in logs.values():
        for log in own:
            ingest_log(db_a, body(log), ADMIN)
    put_matrix(db_a, "fz_front_n", matrix_json(MATRIX))
    assert scores(db_a) == scores(db_b)  # both caches warm
    delete_log(db_a, logs["bike-1"][0].log_id)  # served by worker A
    delete_customer(db_a, "bike-3")
    ref = reference(tmp_path, logs["bike-1"][1:] + logs["bike-2"])
    put_matrix(ref, "fz_front_n", matrix_json(MATRIX))
    assert scores(db_b) == scores(ref)  # worker B is not stale
    assert scores(db_a) == scores(ref)
    for db in (db_a, db_b, ref):
        db.dispose()


def _fold(logs: Sequence[ClassifiedLog]) -> dict[str, Any]:
    """The aggregate of ``logs`` added in this order, computed here from the logs themselves."""
    n = np.zeros(cells.N_CELLS, dtype=np.int64)
    d = np.zeros(cells.N_CELLS)
    duration = distance = 0.0
    for g in logs:
        h = (g.histograms.vertical, g.histograms.lateral, g.histograms.longitudinal)
        assert h[2] is not None  # fleet.testing's logs are of this version
        n = n + np.concatenate([*(t.counts_array().ravel() for t in h), [0]])
        d = d + np.concatenate([*(np.asarray(t.distance_m).ravel() for t in h), [0.0]])
        duration += g.duration_s
        distance += g.distance_m
    return {"logs": len(logs), "records": sum(len(g.seconds) for g in logs),
            "duration_s": duration, "distance_m": distance,
            "first_start_time": min(g.start_time for g in logs),
            "last_start_time": max(g.start_time for g in logs),
            "cells": cells.encode(n, d),
            "vertical_above_top_speed_s": sum(g.histograms.vertical.above_top_speed_s
                                              for g in logs),
            "lateral_above_top_speed_s": sum(g.histograms.lateral.above_top_speed_s
                                             for g in logs),
            "longitudinal_above_top_speed_s": sum(g.histograms.longitudinal.above_top_speed_s
                                                  for g in logs)}


@pytest.mark.slow
def test_erasure_under_concurrent_uploads_keeps_totals_exact(backend, tmp_path: Path,
                                                              request) -> None:
    db = make_database(backend, tmp_path, request)
    watcher = Database(db.settings)  # another worker, its cache warm before the storm
    token = create_token(db, "admin").token
    vehicles = [f"v{k}" for k in range(6)]
    first = [make_log(v, i, 120, seed=100 * k + i) for k, v in enumerate(vehicles)
             for i in range(4)]
    later = [make_log(v, 10 + i, 90, seed=1000 + 100 * k + i) for k, v in enumerate(vehicles)
             for i in range(8) if v != "v5"]
    doomed = [g for k, g in enumerate(first) if g.vehicle_id != "v5" and k % 2 == 0]
    for g in first:
        ingest_log(db, body(g), ADMIN)
    put_matrix(db, "fz_front_n", matrix_json(MATRIX))
    scores(watcher)
    errors: list[str] = []
    with make_client(db) as tc, serve_in_thread(tc.app) as url:
        def poster(part: list[ClassifiedLog]) -> None:
            with httpx.Client(base_url=url, timeout=60, headers={
                    "Authorization": f"Bearer {token}",
                    "Content-Type": "application/json"}) as c:
                for g in part:
                    r = c.post("/v1/logs", content=body(g))
                    if r.status_code != 201:
                        errors.append(f"post {r.status_code}: {r.text[:200]}")

        def deleter() -> None:
            with httpx.Client(base_url=url, timeout=60, headers={
                    "Authorization": f"Bearer {token}"}) as c:
                for g in doomed:
                    r = c.delete(f"/v1/logs/{g.log_id}")
                    if r.status_code != 200:
                        errors.append(f"delete {r.status_code}: {r.text[:200]}")
                    scores(watcher)  # the other worker ranks in between
                r = c.delete("/v1/customers/v5")
                if r.status_code != 200 or r.json()["deleted_logs"] != 4:
                    errors.append(f"erase {r.status_code}: {r.text[:200]}")

        parts = [later[k::8] for k in range(8)]
        with ThreadPoolExecutor(9) as pool:
            futures = [pool.submit(poster, p) for p in parts] + [pool.submit(deleter)]
            for f in futures:
                f.result()
    assert errors == []
    # expected: every surviving log, added in the order the database stored them
    gone = {g.log_id for g in doomed}
    by_id = {g.log_id: g for g in first + later}
    with db.session() as s:
        stored: dict[str, list[str]] = {}
        for v in vehicles:
            row = customer_repo.by_vehicle(s, v)
            if row is None:
                continue
            stored[v] = [decode_document(r.document)["log_id"]
                         for r in log_repo.summaries_of_customer(s, row.id)]
    assert "v5" not in stored
    for v in vehicles[:5]:
        want_ids = [g.log_id for g in first + later if g.vehicle_id == v and
                    g.log_id not in gone]
        assert sorted(stored[v]) == sorted(want_ids)
        assert aggregate(db, v) == _fold([by_id[i] for i in stored[v]]), v
    fresh = Database(db.settings)
    assert scores(watcher) == scores(fresh) == scores(db)
    assert set(scores(fresh)) == set(vehicles[:5])
    for d in (db, watcher, fresh):
        d.dispose()


@pytest.mark.slow
def test_every_worker_of_fleet_serve_ranks_without_erased_data(backend, tmp_path: Path,
                                                               request) -> None:
    import os
    import signal

    from ..test_load import _free_port, _start_server

    db = make_database(backend, tmp_path, request)
    token = create_token(db, "admin").token
    logs = {f"v{k}": [make_log(f"v{k}", i, 200 + 30 * k, seed=10 * k + i) for i in range(2)]
            for k in range(6)}
    for own in logs.values():
        for g in own:
            ingest_log(db, body(g), ADMIN)
    put_matrix(db, "fz_front_n", matrix_json(MATRIX))
    port = _free_port()
    proc = _start_server(db.url.render_as_string(hide_password=False), port,
                         tmp_path / "server.log")  # two workers, each warms its cache
    base = f"http://127.0.0.1:{port}"
    h = {"Authorization": f"Bearer {token}"}

    def ranked() -> tuple[int, dict[str, float]]:
        # a new connection each time, so the kernel hands it to either worker
        doc = httpx.get(f"{base}/v1/ranking", params={"load": "fz_front_n"}, headers=h,
                        timeout=30).json()
        return doc["customer_count"], {c["vehicle_id"]: c["damage_score"]
                                       for c in doc["customers"]}

    try:
        assert {ranked()[0] for _ in range(20)} == {6}
        assert httpx.delete(f"{base}/v1/logs/{logs['v0'][0].log_id}", headers=h,
                            timeout=30).status_code == 200
        assert httpx.delete(f"{base}/v1/customers/v1", headers=h, timeout=30).status_code == 200
        fresh = Database(db.settings)
        want = scores(fresh)
        fresh.dispose()
        assert set(want) == {"v0", "v2", "v3", "v4", "v5"}
        answers = [ranked() for _ in range(30)]
        assert all(a == (5, want) for a in answers), [a for a in answers if a != (5, want)][:2]
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=60)
        db.dispose()

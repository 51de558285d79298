"""Concurrency and crash safety: totals equal the sum over distinct logs, exactly.

Both run on SQLite and PostgreSQL against a real server on 127.0.0.1:
- 50 clients post 2,000 logs, 10 % of them duplicates of earlier ones, and
  retry on errors;
- the same kind of load against ``motoprofile fleet serve`` in a subprocess
  that is killed with SIGKILL halfway and restarted: every log answered
  200/201 is stored, none twice, and each customer's aggregate equals the
  sum of its stored logs (the aggregate is written in the log's transaction).
"""

from __future__ import annotations

import json
import os
import random
import signal
import socket
import subprocess
import sys
import threading
import time
from collections import Counter, defaultdict
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx
import numpy as np
import pytest

from fleet import cells
from fleet.db.engine import Database
from fleet.repositories import customers as customer_repo
from fleet.repositories import logs as log_repo
from fleet.services.auth import create_token
from fleet.services.ingest import decode_document
from fleet.testing import make_log, serve_in_thread, wait_until_healthy
from onboard.classified_log import ClassifiedLog, to_json_dict

from .conftest import make_client, make_database

pytestmark = pytest.mark.slow


def workload(n_posts: int, n_vehicles: int, dup_share: float, seed: int,
             n_seconds: int = 20) -> tuple[list[ClassifiedLog], list[int]]:
    """Distinct logs and the order of posts (indices; ``dup_share`` of them repeats)."""
    rng = random.Random(seed)
    n_distinct = round(n_posts * (1 - dup_share))
    logs = [make_log(f"v{k % n_vehicles:03d}", k // n_vehicles, n_seconds, seed=k)
            for k in range(n_distinct)]
    order = list(range(n_distinct)) + [rng.randrange(n_distinct)
                                       for _ in range(n_posts - n_distinct)]
    rng.shuffle(order)
    return logs, order


def post_all(base_url: str, token: str, bodies: list[bytes], order: list[int], clients: int,
             deadline_s: float = 300.0) -> dict[int, list[int]]:
    """Post ``bodies[i]`` for i in ``order`` from ``clients`` threads, retrying every
    failure until a 200/201/409 comes back; returns the final statuses per log."""
    answers: dict[int, list[int]] = defaultdict(list)
    lock = threading.Lock()
    stop_at = time.monotonic() + deadline_s

    def worker(part: list[int]) -> None:
        with httpx.Client(base_url=base_url, timeout=30.0, headers={
                "Authorization": f"Bearer {token}", "Content-Type": "application/json"}) as c:
            for i in part:
                while True:
                    if time.monotonic() > stop_at:
                        raise TimeoutError("the server never answered")
                    try:
                        r = c.post("/v1/logs", content=bodies[i])
                    except httpx.TransportError:
                        time.sleep(0.05)
                        continue
                    if r.status_code in (200, 201, 409):
                        with lock:
                            answers[i].append(r.status_code)
                        break
                    time.sleep(0.05)  # 429/5xx: retry

    parts = [order[k::clients] for k in range(clients)]
    with ThreadPoolExecutor(clients) as pool:
        for f in [pool.submit(worker, p) for p in parts]:
            f.result()
    return answers


def check_store(db: Database, logs: list[ClassifiedLog], posted: set[int]) -> None:
    """Exactly the posted logs are stored, once, and every aggregate is their sum."""
    want_ids = {logs[i].log_id for i in posted}
    by_vehicle: dict[str, list[ClassifiedLog]] = defaultdict(list)
    for i in posted:
        by_vehicle[logs[i].vehicle_id].append(logs[i])
    with db.session() as s:
        assert log_repo.count(s) == len(want_ids)
        for vehicle, own in by_vehicle.items():
            row = customer_repo.by_vehicle(s, vehicle)
            assert row is not None and row.logs == len(own)
            assert row.records == sum(len(g.seconds) for g in own)
            n, _ = cells.decode(row.cells)
            want = sum(np.concatenate([g.histograms.vertical.counts_array().ravel(),
                                       g.histograms.lateral.counts_array().ravel(),
                                       g.histograms.longitudinal.counts_array().ravel(), [0]])
                       for g in own)
            assert np.array_equal(n, want)
            stored = {decode_document(d)["log_id"] for d in
                      log_repo.documents_of_customer(s, row.id)}
            assert stored == {g.log_id for g in own}


def test_fifty_clients_two_thousand_logs(backend, tmp_path: Path, request) -> None:
    db = make_database(backend, tmp_path, request)
    logs, order = workload(2000, 100, 0.10, seed=1)
    bodies = [json.dumps(to_json_dict(g)).encode() for g in logs]
    token = create_token(db, "admin").token
    with make_client(db) as tc, serve_in_thread(tc.app) as url:
        answers = post_all(url, token, bodies, order, clients=50)
    assert len(order) == 2000 and len(logs) == 1800
    counts = Counter(order)
    for i, statuses in answers.items():
        assert len(statuses) == counts[i]
        assert sorted(statuses) == [200] * (counts[i] - 1) + [201]  # one 201 per distinct log
    check_store(db, logs, set(order))
    db.dispose()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _start_server(url: str, port: int, log: Path) -> subprocess.Popen:
    code = ("import sys, motoprofile.cli as c; c._GROUPS = ('fleet.cli',); "
            "sys.exit(c.main(sys.argv[1:]))")
    env = {**os.environ, "MOTOPROFILE_RATE_LIMIT_PER_S": "0"}
    proc = subprocess.Popen([sys.executable, "-c", code, "fleet", "serve", "--database", url,
                             "--port", str(port), "--workers", "2", "--log-level", "warning"],
                            env=env, stdout=log.open("ab"), stderr=subprocess.STDOUT,
                            start_new_session=True)
    if wait_until_healthy(f"http://127.0.0.1:{port}"):
        return proc
    proc.kill()
    raise RuntimeError(f"the server did not start: {log.read_text()[-2000:]}")


def test_kill_9_during_load(backend, tmp_path: Path, request) -> None:
    db = make_database(backend, tmp_path, request)
    url = db.url.render_as_string(hide_password=False)
    logs, order = workload(600, 30, 0.10, seed=2, n_seconds=300)
    bodies = [json.dumps(to_json_dict(g)).encode() for g in logs]
    token = create_token(db, "admin").token
    port = _free_port()
    server_log = tmp_path / "server.log"
    proc = _start_server(url, port, server_log)
    killed = threading.Event()

    def killer() -> None:
        # kill the whole process group (uvicorn's supervisor and its workers) mid-load,
        # once some logs are in (polling the database, not a fixed delay)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            with db.session() as s:
                if log_repo.count(s) >= 20:
                    break
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        killed.set()

    restarted: list[subprocess.Popen] = []
    stored_at_kill: list[int] = []

    def restarter() -> None:
        killed.wait()
        with db.session() as s:
            stored_at_kill.append(log_repo.count(s))
        restarted.append(_start_server(url, port, server_log))

    threads = [threading.Thread(target=killer), threading.Thread(target=restarter)]
    for t in threads:
        t.start()
    try:
        answers = post_all(f"http://127.0.0.1:{port}", token, bodies, order, clients=10)
    finally:
        for t in threads:
            t.join()
        for p in restarted:
            os.killpg(p.pid, signal.SIGTERM)
            p.wait(timeout=30)
    assert killed.is_set() and 0 < stored_at_kill[0] < len(logs)  # killed mid-load
    confirmed = {i for i, st in answers.items() if any(s in (200, 201) for s in st)}
    assert confirmed == set(order)  # the clients retried until every log was confirmed
    assert all(409 not in st for st in answers.values())
    check_store(db, logs, confirmed)
    db.dispose()

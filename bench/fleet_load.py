"""Fleet service figures: ingest of one-hour logs, and ranking a million customers.

Ingest: starts ``motoprofile fleet serve`` on 127.0.0.1 (SQLite, and
PostgreSQL if a server is given) and posts realistic one-hour classified
logs (3,600 per-second records, 40 curves, about 410 kB of JSON each) from
an asyncio load generator on the same machine, ``--clients`` requests in
flight. Prints logs/s and the p50/p99 latency. Every body is a distinct log
(its log_id and vehicle_id are rewritten in a template body, so the
generator costs next to nothing).

Ranking: seeds ``--customers`` customers straight into the database
(realistic sparse histograms, 30 vertical and 15 lateral non-empty cells
each), puts four damage matrices and times the ranking of all customers
for the four loads in one call: the service function (server time) and
the HTTP request with ``limit=10``.

    .venv/bin/python bench/fleet_load.py                    # SQLite only
    MOTOPROFILE_TEST_POSTGRES_URL=postgresql://... .venv/bin/python bench/fleet_load.py
    .venv/bin/python bench/fleet_load.py --part ranking --customers 100000

PostgreSQL runs use a throwaway database on that server, dropped at the end.
Network traffic goes to 127.0.0.1 only. Not a test: it prints figures.
"""

from __future__ import annotations

import argparse
import asyncio
import gzip
import json
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager

import httpx
import numpy as np

from fleet import cells
from fleet.db.engine import Database, normalise_url
from fleet.db.migrate import upgrade
from fleet.services.auth import create_token
from fleet.services.matrices import put_matrix
from fleet.services.ranking import rank_customers
from fleet.settings import Settings
from fleet.testing import make_log
from onboard.classified_log import to_json_dict
from onboard.damage_matrix import DamageMatrix
from onboard.damage_matrix import to_json_dict as matrix_json
from onboard.histograms import lateral_valid_cells

__all__: list[str] = []

GZIP = True
"""Post gzip bodies, as the onboard uploader does (``--encoding``)."""
LOADS = ("fz_front_n", "fz_rear_n", "fx_front_n", "fy_front_n")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextmanager
def throwaway_database(kind: str, pg_url: str | None) -> Iterator[str]:
    """A fresh, migrated database URL of ``kind`` (sqlite or postgresql)."""
    if kind == "sqlite":
        with tempfile.TemporaryDirectory(prefix="fleet-bench-") as d:
            url = f"sqlite:///{d}/fleet.sqlite3"
            upgrade(Database(Settings(database_url=url)))
            yield url
        return
    import psycopg

    if not pg_url:
        raise SystemExit("no PostgreSQL URL")
    base = normalise_url(pg_url)
    name = f"mp_bench_{uuid.uuid4().hex[:10]}"

    def admin() -> psycopg.Connection:
        return psycopg.connect(host=base.host, port=base.port or 5432, user=base.username,
                               password=base.password, dbname=base.database, autocommit=True)

    with admin() as conn:
        conn.execute(f'CREATE DATABASE "{name}"')
    url = base.set(database=name).render_as_string(hide_password=False)
    try:
        db = Database(Settings(database_url=url))
        upgrade(db)
        db.dispose()
        yield url
    finally:
        with admin() as conn:
            conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


@contextmanager
def server(url: str, workers: int) -> Iterator[tuple[str, int]]:
    port = free_port()
    # only the fleet command group: the bench must not depend on other groups' state
    code = ("import sys, motoprofile.cli as c; c._GROUPS = ('fleet.cli',); "
            "sys.exit(c.main(sys.argv[1:]))")
    env = {**os.environ, "MOTOPROFILE_RATE_LIMIT_PER_S": "0"}
    proc = subprocess.Popen([sys.executable, "-c", code, "fleet", "serve", "--database", url,
                             "--port", str(port), "--workers", str(workers),
                             "--log-level", "warning"], env=env, start_new_session=True)
    base = f"http://127.0.0.1:{port}"
    try:
        for _ in range(600):
            try:
                if httpx.get(base + "/v1/health", timeout=1).status_code == 200:
                    break
            except httpx.TransportError:
                time.sleep(0.1)
        else:
            raise SystemExit("the server did not start")
        yield base, proc.pid
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=60)


def bodies(n: int, n_templates: int = 8, gzipped: bool = False) -> list[bytes]:
    """n distinct one-hour log bodies (log_id and vehicle_id rewritten per body),
    gzip-compressed as the onboard uploader sends them if ``gzipped``."""
    templates = []
    for t in range(n_templates):
        log = make_log("vehicle-template-0000000", t, 3600, seed=t, curve_every_s=90)
        templates.append((json.dumps(to_json_dict(log), separators=(",", ":")).encode(),
                          log.log_id.encode()))
    out = []
    for k in range(n):
        text, log_id = templates[k % n_templates]
        vehicle = f"vehicle-{k % 5000:016d}".encode()  # same length as the template's id
        out.append(text.replace(log_id, str(uuid.uuid4()).encode())
                   .replace(b"vehicle-template-0000000", vehicle))
    if gzipped:
        out = [gzip.compress(b, compresslevel=6, mtime=0) for b in out]
    return out


def _cpu_s(pid: int) -> tuple[float, float, float]:
    """CPU seconds (user + system) so far of the server process with its workers (its
    process group), of every PostgreSQL server process (0 on SQLite), and the
    server's system (kernel) part."""
    tick = os.sysconf("SC_CLK_TCK")
    server = database = kernel = 0.0
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                comm, _, rest = f.read().partition(" (")[2].rpartition(")")
        except OSError:
            continue
        fields = rest.split()
        used = (int(fields[11]) + int(fields[12])) / tick
        # fields[2] is the process group: the server runs in its own session
        if int(fields[2]) == pid or int(entry) == pid:
            server += used
            kernel += int(fields[12]) / tick
        elif comm.startswith("postgres"):
            database += used
    return server, database, kernel


class RawClient:
    """A minimal HTTP/1.1 keep-alive client on asyncio streams: prebuilt request bytes,
    responses read by Content-Length. Costs far less CPU than a full client library, so
    the figures are the server's, not the load generator's (it shares the 2 cores)."""

    def __init__(self, host: str, port: int, token: str) -> None:
        self.host, self.port = host, port
        encoding = "Content-Encoding: gzip\r\n" if GZIP else ""
        self.head = (f"POST /v1/logs HTTP/1.1\r\nHost: {host}:{port}\r\n"
                     f"Authorization: Bearer {token}\r\nContent-Type: application/json\r\n"
                     f"{encoding}Content-Length: ").encode()
        self.reader: asyncio.StreamReader | None = None
        self.writer: asyncio.StreamWriter | None = None

    async def post(self, body: bytes) -> int:
        # a keep-alive connection the server closed while idle answers nothing: send
        # again on a new one (the server never saw the request)
        for _ in range(2):
            if self.writer is None:
                self.reader, self.writer = await asyncio.open_connection(self.host, self.port)
            assert self.reader is not None
            try:
                self.writer.write(self.head + str(len(body)).encode() + b"\r\n\r\n" + body)
                await self.writer.drain()
                status_line = await self.reader.readline()
            except ConnectionError:
                status_line = b""
            if status_line:
                break
            self.writer.close()
            self.writer = None
        else:
            raise SystemExit("the server closed the connection twice without answering")
        length = 0
        while True:
            line = await self.reader.readline()
            if line in (b"\r\n", b""):
                break
            name, _, value = line.partition(b":")
            if name.strip().lower() == b"content-length":
                length = int(value)
        await self.reader.readexactly(length)
        return int(status_line.split()[1])

    async def close(self) -> None:
        if self.writer is not None:
            self.writer.close()


def _split(base: str) -> tuple[str, int]:
    host, port = base.removeprefix("http://").split(":")
    return host, int(port)


async def post_closed_loop(base: str, token: str, payload: list[bytes],
                           clients: int) -> list[float]:
    """``clients`` connections, each posting the next log as soon as its last is answered."""
    latencies: list[float] = []
    queue: asyncio.Queue[bytes] = asyncio.Queue()
    for b in payload:
        queue.put_nowait(b)
    host, port = _split(base)

    async def worker() -> None:
        c = RawClient(host, port, token)
        try:
            while not queue.empty():
                b = queue.get_nowait()
                t0 = time.perf_counter()
                status = await c.post(b)
                latencies.append(time.perf_counter() - t0)
                if status != 201:
                    raise SystemExit(f"unexpected answer {status}")
        finally:
            await c.close()

    await asyncio.gather(*(worker() for _ in range(clients)))
    return latencies


async def post_open_loop(base: str, token: str, payload: list[bytes],
                         rate: float) -> list[float]:
    """Logs arrive at ``rate`` per second (Poisson, like independent vehicles), each on
    a free connection; latency counts from the arrival, so a server that falls behind
    shows it (no coordinated omission)."""
    host, port = _split(base)
    idle: list[RawClient] = []
    latencies: list[float] = []
    rng = np.random.default_rng(7)
    arrivals = np.cumsum(rng.exponential(1.0 / rate, len(payload)))
    start = time.perf_counter() + 0.05

    async def one(b: bytes, due: float) -> None:
        c = idle.pop() if idle else RawClient(host, port, token)
        status = await c.post(b)
        latencies.append(time.perf_counter() - due)
        idle.append(c)
        if status != 201:
            raise SystemExit(f"unexpected answer {status}")

    tasks = []
    for b, t in zip(payload, arrivals, strict=True):
        due = start + float(t)
        delay = due - time.perf_counter()
        if delay > 0:
            await asyncio.sleep(delay)
        tasks.append(asyncio.create_task(one(b, due)))
    await asyncio.gather(*tasks)
    for c in idle:
        await c.close()
    return latencies


def _report(kind: str, how: str, n: int, wall: float, lat: list[float], gen_cpu: float,
            cpu: tuple[float, float, float]) -> None:
    q = statistics.quantiles(lat, n=100)
    db = f", PostgreSQL {cpu[1] / n * 1e3:.1f} ms/log" if kind == "postgresql" else ""
    print(f"ingest {kind:<10} {how}: {n} logs in {wall:.1f} s = {n / wall:.1f} logs/s; "
          f"latency p50 {q[49] * 1e3:.0f} ms, p99 {q[98] * 1e3:.0f} ms; CPU: server "
          f"{cpu[0] / n * 1e3:.1f} ms/log ({cpu[2] / n * 1e3:.1f} in the kernel){db}, load "
          f"generator {gen_cpu / n * 1e3:.1f} ms/log")


def bench_ingest(kind: str, pg_url: str | None, n_logs: int, clients: int, workers: int,
                 rate: float | None) -> None:
    payload = bodies(2 * n_logs + clients, gzipped=GZIP)
    with throwaway_database(kind, pg_url) as url:
        db = Database(Settings(database_url=url))
        token = create_token(db, "admin").token
        db.dispose()
        with server(url, workers) as (base, pid):
            asyncio.run(post_closed_loop(base, token, payload[:clients], clients))  # warm-up
            runs = [(f"workers={workers} closed loop, {clients} in flight",
                     lambda b: post_closed_loop(base, token, b, clients))]
            if rate:
                runs.append((f"workers={workers} open loop at {rate:g} logs/s (Poisson)",
                             lambda b: post_open_loop(base, token, b, rate)))
            for k, (how, run) in enumerate(runs):
                chunk = payload[clients + k * n_logs:clients + (k + 1) * n_logs]
                t0, c0, s0 = time.perf_counter(), time.process_time(), _cpu_s(pid)
                lat = asyncio.run(run(chunk))
                wall, gen_cpu = time.perf_counter() - t0, time.process_time() - c0
                s1 = _cpu_s(pid)
                _report(kind, how, n_logs, wall, lat, gen_cpu,
                        (s1[0] - s0[0], s1[1] - s0[1], s1[2] - s0[2]))


def matrices() -> list[DamageMatrix]:
    rng = np.random.default_rng(0)
    out = []
    for load in LOADS[:3]:
        v = rng.random((8, 12)) * 100
        v[7, :] = np.nan
        v[4:, 6:] = np.nan
        out.append(DamageMatrix.from_array(load, "vertical", v))
    lat = np.where(lateral_valid_cells(), rng.random((12, 12)) * 100, np.nan)
    out.append(DamageMatrix.from_array(LOADS[3], "lateral", lat))
    return out


def customer_rows(start: int, stop: int, rng: np.random.Generator) -> list[tuple]:
    """Rows of customers start..stop-1: 30 vertical and 15 lateral non-empty cells each."""
    k = stop - start
    vc = np.argsort(rng.random((k, cells.VERTICAL_CELLS)), axis=1)[:, :30]
    lc = cells.VERTICAL_CELLS + np.argsort(rng.random((k, cells.LATERAL_CELLS)), axis=1)[:, :15]
    idx = np.sort(np.concatenate([vc, lc], axis=1), axis=1)
    rec = np.empty(idx.shape, dtype=cells.CELL_DTYPE)
    rec["cell"], rec["n"] = idx, rng.integers(1, 5000, idx.shape)
    rec["d"] = rec["n"] * 20.0
    secs = rec["n"].sum(axis=1)
    blob, size = rec.tobytes(), idx.shape[1] * cells.CELL_DTYPE.itemsize
    return [(f"customer-{start + i:08d}", 10, int(secs[i]), float(secs[i]), secs[i] * 20.0,
             blob[i * size:(i + 1) * size], 0, 0, start + i + 1) for i in range(k)]


def seed_customers(url: str, n: int, batch: int = 50_000) -> None:
    """Insert n customers directly (what n customers' logs would have summed to)."""
    rng = np.random.default_rng(1)
    db = Database(Settings(database_url=url))
    raw = db.write_engine.raw_connection()
    cur = raw.cursor()
    cols = ("vehicle_id, logs, records, duration_s, distance_m, cells, "
            "vertical_above_top_speed_s, lateral_above_top_speed_s, change_seq")
    for start in range(0, n, batch):
        rows = customer_rows(start, min(n, start + batch), rng)
        if db.dialect == "sqlite":
            cur.execute("BEGIN")  # the connection is in autocommit mode (see fleet.db.engine)
            cur.executemany(f"INSERT INTO customers ({cols}) VALUES ({', '.join('?' * 9)})",
                            rows)
        else:
            with cur.copy(f"COPY customers ({cols}) FROM STDIN") as copy:
                for row in rows:
                    copy.write_row(row)
        if db.dialect == "sqlite":
            cur.execute("COMMIT")
        else:
            raw.commit()
    # the counter must be past every seeded change_seq, as the service's inserts keep it
    if db.dialect == "sqlite":
        cur.execute("BEGIN")
    cur.execute(f"UPDATE change_counter SET seq = {n}")
    if db.dialect == "sqlite":
        cur.execute("COMMIT")
    else:
        raw.commit()
    cur.close()
    raw.close()
    db.dispose()


def bench_ranking(kind: str, pg_url: str | None, n: int) -> None:
    with throwaway_database(kind, pg_url) as url:
        t0 = time.perf_counter()
        seed_customers(url, n)
        seeded = time.perf_counter() - t0
        db = Database(Settings(database_url=url))
        for m in matrices():
            put_matrix(db, m.load, matrix_json(m))
        t1 = time.perf_counter()
        rank_customers(db, LOADS, 95.0, limit=10)  # reads every customer once
        cold = time.perf_counter() - t1
        times = []
        for _ in range(5):
            t1 = time.perf_counter()
            result = rank_customers(db, LOADS, 95.0, limit=10)
            times.append(time.perf_counter() - t1)
        full = time.perf_counter()
        rank_customers(db, LOADS[:1], 95.0)  # every customer in the answer
        full = time.perf_counter() - full
        token = create_token(db, "analyst").token
        db.dispose()
        started = time.perf_counter()
        with server(url, 1) as (base, _):
            up = time.perf_counter() - started
            # the worker warms its ranking cache in the background (MOTOPROFILE_WARM_RANKING)
            while "motoprofile_ranking_warmup_seconds NaN" in httpx.get(
                    base + "/v1/metrics", timeout=60).text:
                time.sleep(0.2)
            warmed = time.perf_counter() - started
            params: list[tuple[str, str | int | float | bool | None]] = [
                ("load", x) for x in LOADS]
            params.append(("limit", 10))
            h = {"Authorization": f"Bearer {token}"}
            http = []
            for _ in range(5):
                t2 = time.perf_counter()
                httpx.get(base + "/v1/ranking", params=params, headers=h,
                          timeout=600).raise_for_status()
                http.append(time.perf_counter() - t2)
    d = result[0].design_relevant
    print(f"ranking {kind:<10} {n} customers x {len(LOADS)} loads, limit=10: server time "
          f"{min(times) * 1e3:.0f} ms warm (median of 5: {statistics.median(times) * 1e3:.0f} "
          f"ms), {cold:.1f} s cold (first read of every customer); fleet serve: up in "
          f"{up:.1f} s, cache warmed in the background by {warmed:.1f} s, then over HTTP "
          f"first call {http[0] * 1e3:.0f} ms, best {min(http) * 1e3:.0f} ms; all {n} ranks of "
          f"one load {full:.1f} s; seeded in {seeded:.0f} s; "
          f"P95 customer {d.vehicle_id if d else None}")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--part", choices=["ingest", "ranking", "all"], default="all")
    p.add_argument("--database", choices=["sqlite", "postgresql", "both"], default="both")
    p.add_argument("--logs", type=int, default=600, help="logs to post per database")
    p.add_argument("--clients", type=int, default=16,
                   help="requests in flight in the closed-loop run")
    p.add_argument("--rate", type=float,
                   help="also post at this arrival rate, logs/s (default: 50 on SQLite, "
                        "100 on PostgreSQL, the issue's goals)")
    p.add_argument("--customers", type=int, default=1_000_000)
    p.add_argument("--sqlite-workers", type=int, default=2)
    p.add_argument("--postgres-workers", type=int, default=2)
    p.add_argument("--encoding", choices=["gzip", "identity"], default="gzip",
                   help="post bodies gzipped, as the onboard uploader does (default), or as "
                        "plain JSON")
    args = p.parse_args()
    global GZIP
    GZIP = args.encoding == "gzip"
    pg_url = os.environ.get("MOTOPROFILE_BENCH_POSTGRES_URL") or os.environ.get(
        "MOTOPROFILE_TEST_POSTGRES_URL")
    kinds = ["sqlite", "postgresql"] if args.database == "both" else [args.database]
    if "postgresql" in kinds and not pg_url:
        print("PostgreSQL skipped: set MOTOPROFILE_TEST_POSTGRES_URL "
              "(.ci/setup.d/20-postgresql.sh starts a server and prints it)")
        kinds.remove("postgresql")
    print(f"fleet bench on {os.cpu_count()} cores, load generator on the same machine; "
          f"bodies {'gzip' if GZIP else 'plain JSON'}")
    for kind in kinds:
        workers = args.sqlite_workers if kind == "sqlite" else args.postgres_workers
        if args.part in ("ingest", "all"):
            rate = args.rate or (50.0 if kind == "sqlite" else 100.0)
            bench_ingest(kind, pg_url, args.logs, args.clients, workers, rate)
        if args.part in ("ranking", "all"):
            bench_ranking(kind, pg_url, args.customers)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Classified logs made in microseconds, for the fleet's tests and benchmarks.

:func:`make_log` builds a valid ``motoprofile.classified-log/1`` log straight
from the :mod:`onboard.classified_log` dataclasses (no signal processing):
``n_seconds`` per-second records of a random but reproducible ride with
road classes, speeds, curves and the histograms those records give. A
one-hour log (3,600 records, a few dozen curves) is what the ingest
benchmark posts.


:func:`serve_in_thread` runs an app on 127.0.0.1 with uvicorn for tests
that need a real server (uploader, concurrency); :func:`serve_sqlite` does so
for a fresh service on a new SQLite database in a folder.

Imports numpy, the standard library, :mod:`onboard` (and uvicorn when serving).
"""

from __future__ import annotations

import math
import threading
import time
import zlib
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import UTC, datetime, timedelta
from typing import Any

import numpy as np

from onboard.classified_log import (
    ClassifiedLog,
    SecondRecord,
    VehicleModelRef,
    histograms_from_records,
    make_log_id,
    vehicle_fingerprint,
)
from onboard.constants import G_MPS2
from onboard.curves import Curve
from onboard.histograms import ROAD_CLASSES

__all__ = ["T0", "make_log", "serve_in_thread", "serve_sqlite", "wait_until_healthy"]

T0 = datetime(2026, 5, 1, 8, 0, tzinfo=UTC)
"""Start time of the first log of a vehicle in :func:`make_log`."""

_VEHICLE = VehicleModelRef(name="test-bike", fingerprint=vehicle_fingerprint({"bike": "test"}))


def make_log(vehicle_id: str, index: int = 0, n_seconds: int = 60, *, seed: int | None = None,
             curve_every_s: int = 90, gps: bool = False,
             longitudinal: bool = True) -> ClassifiedLog:
    """A reproducible classified log of ``n_seconds`` seconds for ``vehicle_id``.

    ``index`` numbers the vehicle's logs: it sets the start time
    (:data:`T0` + ``index`` hours) and, with ``vehicle_id``, the log id and
    the default ``seed``. Speeds (m/s) wander between standstill and 45 m/s,
    classes mostly A..D; a curve of 6..20 s starts every ``curve_every_s``
    seconds. ``gps=True`` adds a small GPS object (the fleet drops it unless
    told to keep GPS). Each riding second carries its acceleration (the change of
    speed to the next second, m/s^2) and the log its longitudinal histogram;
    ``longitudinal=False`` makes a log as motoprofile wrote them before it
    measured longitudinal acceleration (neither).
    """
    # zlib.crc32, not hash(): str hashes change with PYTHONHASHSEED, so every
    # process (and every pytest-xdist worker) drew a different log.
    rng = np.random.default_rng(seed if seed is not None else
                                zlib.crc32(f"{vehicle_id}\x00{index}".encode()))
    speed = np.clip(np.cumsum(rng.normal(0.0, 1.5, n_seconds)) + 20.0, 0.0, 45.0)
    klass = rng.choice(4, size=n_seconds, p=[0.35, 0.4, 0.2, 0.05])
    curv = np.full(n_seconds, math.nan)
    curves: list[Curve] = []
    dist = np.cumsum(speed) - speed
    for start in range(5, n_seconds - 25, max(curve_every_s, 25)):
        length_s = int(rng.integers(6, 20))
        c_1pm = float(min(9.0 / max(speed[start:start + length_s].mean(), 3.0) ** 2, 0.3))
        curv[start:start + length_s] = c_1pm
        v = float(speed[start:start + length_s].mean())
        curves.append(Curve(
            start_t_s=float(start), end_t_s=float(start + length_s),
            start_distance_m=float(dist[start]),
            length_m=float(speed[start:start + length_s].sum()),
            mean_curvature_1pm=c_1pm, max_curvature_1pm=c_1pm * 1.2,
            direction="left" if rng.random() < 0.5 else "right",
            mean_speed_mps=v, max_lean_rad=float(math.atan(v * v * c_1pm * 1.2 / G_MPS2))))
    accel = np.round(np.diff(speed, append=speed[-1:]), 3)
    records = []
    for k in range(n_seconds):
        v = float(speed[k])
        moving = v >= 2.5
        records.append(SecondRecord(
            t_s=float(k), distance_m=v, speed_mps=v,
            road_class=ROAD_CLASSES[int(klass[k])] if moving else None,
            reason=None if moving else "standstill",
            curvature_1pm=float(curv[k]) if moving and not math.isnan(curv[k]) else None,
            accel_lon_mps2=float(accel[k]) if moving and longitudinal else None))
    start_time = T0 + timedelta(hours=index)
    return ClassifiedLog(
        log_id=make_log_id(vehicle_id, start_time, f"fleet.testing:{index}"),
        vehicle_id=vehicle_id, start_time=start_time, duration_s=float(n_seconds),
        distance_m=float(speed.sum()), vehicle_model=_VEHICLE,
        classifier={"window_s": 4.0}, seconds=tuple(records), curves=tuple(curves),
        histograms=histograms_from_records(records, longitudinal=longitudinal),
        rejected_frames={"crc": 1},
        gps={"lat_deg": [48.1, 48.2], "lon_deg": [11.5, 11.6]} if gps else None)


@contextmanager
def serve_in_thread(app: Any, **options: Any) -> Iterator[str]:
    """Run ``app`` with uvicorn on 127.0.0.1 (a free port) in a thread; yields the base URL.

    It runs as ``fleet serve`` runs it (:class:`fleet.server.FleetConfig`: slow-client
    timeouts); ``options`` go to that config, e.g. ``client_limits`` or
    ``limit_concurrency``.
    """
    import uvicorn

    from fleet.server import FleetConfig

    config = FleetConfig(app, host="127.0.0.1", port=0, log_level="warning",
                         access_log=False, lifespan="on", **options)
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, name="fleet-test-server", daemon=True)
    thread.start()
    deadline = time.monotonic() + 20.0
    while not server.started:
        if not thread.is_alive() or time.monotonic() > deadline:
            raise RuntimeError("the test server did not start")
        time.sleep(0.01)
    port = server.servers[0].sockets[0].getsockname()[1]
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        server.should_exit = True
        thread.join(timeout=20.0)


@contextmanager
def serve_sqlite(folder: Any) -> Iterator[tuple[str, Any]]:
    """A real fleet service on a new, migrated SQLite database in ``folder`` (rate limit
    off); yields its base URL and the :class:`fleet.db.engine.Database`."""
    from pathlib import Path

    from fleet.api.deps import get_database
    from fleet.app import create_app
    from fleet.db.engine import Database
    from fleet.db.migrate import upgrade
    from fleet.settings import Settings

    db = Database(Settings(database_url=f"sqlite:///{Path(folder)}/fleet.sqlite3"))
    upgrade(db)
    app = create_app(Settings(database_url="sqlite:////nonexistent/configured.sqlite3",
                              rate_limit_per_s=0))
    app.dependency_overrides[get_database] = lambda: db
    try:
        with serve_in_thread(app) as url:
            yield url, db
    finally:
        db.dispose()


def wait_until_healthy(base_url: str, timeout_s: float = 60.0) -> bool:
    """Whether ``GET {base_url}/v1/health`` answered 200 within ``timeout_s`` (a server
    started in another process; asked every 0.1 s)."""
    import httpx

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            if httpx.get(f"{base_url}/v1/health", timeout=1).status_code == 200:
                return True
        except httpx.TransportError:
            pass
        time.sleep(0.1)
    return False

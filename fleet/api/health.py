"""``/v1/health`` (no token; see :mod:`fleet.services.health`) and ``/v1/metrics``
(Prometheus text, no token)."""

from __future__ import annotations

import math

from fastapi import APIRouter, Request
from fastapi.responses import JSONResponse, PlainTextResponse
from sqlalchemy.exc import DBAPIError

from fleet.api.deps import DatabaseDep, MetricsDep, SettingsDep, state_of
from fleet.api.schemas import ErrorPublic, HealthPublic
from fleet.db.migrate import current_revision, head_revision
from fleet.services.health import WriteProbe, stored_counts
from fleet.services.ranking import ScoreCache

__all__ = ["router"]

router = APIRouter(prefix="/v1", tags=["operations"])


@router.get("/health", response_model=HealthPublic,
            summary="Can the service store a log: its database up, migrated and writable",
            description=(
                "200 when the database answers, is at the expected schema revision and a "
                "write commits (checked at most every MOTOPROFILE_HEALTH_PROBE_S per worker; "
                "on SQLite also that MOTOPROFILE_HEALTH_MIN_FREE_BYTES are left on its disk); "
                "else 503 with `database` saying what is wrong."),
            responses={503: {"model": HealthPublic,
                             "description": "database down, behind, read-only or full"}})
def health(db: DatabaseDep, settings: SettingsDep) -> JSONResponse:
    expected = head_revision()
    writable, free = None, None
    try:
        revision = current_revision(db)
        database = ("ok" if revision == expected
                    else "schema behind: run 'motoprofile fleet migrate'")
    except DBAPIError:
        revision, database = None, "unreachable"
    if database == "ok":
        check = WriteProbe.of(db, settings.health_probe_s,
                              settings.health_min_free_bytes).check(db)
        writable, free = check.wrote, check.free_bytes
        database = check.problem or "ok"
    ok = database == "ok"
    body = HealthPublic(status="ok" if ok else "degraded", database=database,
                        schema_revision=revision, expected_revision=expected,
                        writable=writable, free_bytes=free)
    return JSONResponse(body.model_dump(), status_code=200 if ok else 503)


@router.get("/metrics", response_class=PlainTextResponse,
            summary="Prometheus metrics of this worker",
            responses={200: {"content": {"text/plain": {"schema": {"type": "string"}}}},
                       503: {"model": ErrorPublic}})
def metrics(db: DatabaseDep, m: MetricsDep, request: Request) -> PlainTextResponse:
    counts = stored_counts(db)
    gauges = {"motoprofile_customers": float(counts["customers"]),
              "motoprofile_logs_stored": float(counts["logs"])}
    # this worker's ranking cache: customers scored, and how long its warm-up took
    cache = ScoreCache.of(db)
    gauges["motoprofile_ranking_cache_customers"] = float(len(cache.vehicle_id))
    warm = state_of(request).ranking_warmup_s
    gauges["motoprofile_ranking_warmup_seconds"] = math.nan if warm is None else warm
    # the last write probe of /v1/health in this worker (none yet: NaN)
    probe = db.derived.get("health")
    last = probe.last if isinstance(probe, WriteProbe) else None
    gauges["motoprofile_database_writable"] = math.nan if last is None else float(last.ok)
    return PlainTextResponse(m.render(gauges), media_type="text/plain; version=0.0.4")

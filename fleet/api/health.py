"""``/v1/health`` (no token) and ``/v1/metrics`` (Prometheus text, no token)."""

from __future__ import annotations

import math

from fastapi import APIRouter, Request
from fastapi.responses import JSONResponse, PlainTextResponse
from sqlalchemy.exc import DBAPIError

from fleet.api.deps import DatabaseDep, MetricsDep, state_of
from fleet.api.schemas import ErrorPublic, HealthPublic
from fleet.db.migrate import current_revision, head_revision
from fleet.repositories import customers as customer_repo
from fleet.repositories import logs as log_repo
from fleet.services.ranking import ScoreCache

__all__ = ["router"]

router = APIRouter(prefix="/v1", tags=["operations"])


@router.get("/health", response_model=HealthPublic, summary="Is the service and its database up",
            responses={503: {"model": HealthPublic, "description": "database down or behind"}})
def health(db: DatabaseDep) -> JSONResponse:
    expected = head_revision()
    try:
        revision = current_revision(db)
        database = ("ok" if revision == expected
                    else "schema behind: run 'motoprofile fleet migrate'")
    except DBAPIError:
        revision, database = None, "unreachable"
    ok = database == "ok"
    body = HealthPublic(status="ok" if ok else "degraded", database=database,
                        schema_revision=revision, expected_revision=expected)
    return JSONResponse(body.model_dump(), status_code=200 if ok else 503)


@router.get("/metrics", response_class=PlainTextResponse,
            summary="Prometheus metrics of this worker",
            responses={200: {"content": {"text/plain": {"schema": {"type": "string"}}}},
                       503: {"model": ErrorPublic}})
def metrics(db: DatabaseDep, m: MetricsDep, request: Request) -> PlainTextResponse:
    with db.session() as s:
        gauges = {"motoprofile_customers": float(customer_repo.count(s)),
                  "motoprofile_logs_stored": float(log_repo.count(s))}
    # this worker's ranking cache: customers scored, and how long its warm-up took
    cache = ScoreCache.of(db)
    gauges["motoprofile_ranking_cache_customers"] = float(len(cache.vehicle_id))
    warm = state_of(request).ranking_warmup_s
    gauges["motoprofile_ranking_warmup_seconds"] = math.nan if warm is None else warm
    return PlainTextResponse(m.render(gauges), media_type="text/plain; version=0.0.4")

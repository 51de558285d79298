"""``POST /v1/logs``: vehicles post classified logs; ``DELETE /v1/logs/{log_id}``: admins
erase one."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request
from fastapi.responses import JSONResponse
from starlette.concurrency import run_in_threadpool

from fleet.api._body import require_json
from fleet.api._responses import errors
from fleet.api.deps import AdminDep, CurrentPrincipal, DatabaseDep, MetricsDep, SettingsDep
from fleet.api.schemas import CLASSIFIED_LOG_SCHEMA, ErasedPublic, LogAcceptedPublic
from fleet.db.engine import Database
from fleet.errors import (
    Forbidden,
    InvalidDocument,
    LogConflict,
    NotFound,
    TotalsOverflow,
    UnsupportedEncoding,
)
from fleet.services.auth import Principal
from fleet.services.erasure import Erased, delete_log
from fleet.services.ingest import IngestResult, inflate_gzip, ingest_log
from fleet.settings import Settings

__all__ = ["add_example", "erased_public", "example_log", "router"]

router = APIRouter(prefix="/v1", tags=["logs"])


def example_log() -> dict[str, Any]:
    """A small valid classified log for the OpenAPI document.

    Shipped as ``fleet/data/example-log.json`` (production code runs no test
    helper; ``tests/fleet/test_ops.py`` checks that the file is a log the
    service accepts and still what ``fleet.testing.make_log`` builds).
    """
    import json
    from importlib.resources import files

    doc: dict[str, Any] = json.loads(
        files("fleet").joinpath("data/example-log.json").read_text(encoding="utf-8"))
    return doc


def add_example(openapi: dict[str, Any]) -> dict[str, Any]:
    """Put :func:`example_log` into a generated OpenAPI document (FastAPI drops the
    ``null`` values of an example given in ``openapi_extra``, and a log needs them)."""
    body = openapi["paths"]["/v1/logs"]["post"]["requestBody"]["content"]["application/json"]
    body["example"] = example_log()
    return openapi


def _ingest(db: Database, body: bytes, principal: Principal, settings: Settings,
            gzipped: bool) -> IngestResult:
    if not gzipped:
        return ingest_log(db, body, principal, store_gps=settings.store_gps)
    text = inflate_gzip(body, settings.upload_max_bytes)
    return ingest_log(db, text, principal, store_gps=settings.store_gps, gzipped=body)


@router.post(
    "/logs", status_code=201, response_model=LogAcceptedPublic,
    summary="Post a classified log (idempotent by log_id)",
    description=(
        "Stores a motoprofile.classified-log/1 document once. 201: stored now; 200: the "
        "same document was already stored (nothing changes); 409: the log_id is stored "
        "with other content. A vehicle token posts for its own vehicle_id only. The "
        "customer's totals and histograms are updated in the same transaction. The "
        "body is JSON (Content-Type: application/json, else 415) and may be "
        "gzip-compressed (Content-Encoding: gzip); the size limit applies to it before "
        "and after inflating. The document is closed: unknown keys are refused (422), "
        "not dropped, and so is a key given twice in one object and nesting deeper than "
        "32 levels. Values must be physically possible for a motorcycle (the bounds are "
        "in the schema: speeds up to 120 m/s, per-second records 1 s apart, a log at "
        "most a week); a log that would take the customer's totals out of range is a "
        "409."),
    responses={200: {"model": LogAcceptedPublic, "description": "already stored"},
               **errors(403, 409, 413, 415, 422)},
    openapi_extra={"requestBody": {"required": True, "content": {"application/json": {
        "schema": CLASSIFIED_LOG_SCHEMA}}}},
)
async def post_log(request: Request, principal: CurrentPrincipal, db: DatabaseDep,
                   settings: SettingsDep, metrics: MetricsDep) -> JSONResponse:
    require_json(request)
    body = await request.body()
    encoding = request.headers.get("content-encoding", "identity").strip().lower()
    if encoding not in ("identity", "gzip"):
        raise UnsupportedEncoding(f"Content-Encoding {encoding!r} is not read here; send "
                                  "the log as JSON or gzip")
    try:
        result = await run_in_threadpool(_ingest, db, body, principal, settings,
                                         encoding == "gzip")
    except (InvalidDocument, Forbidden, LogConflict, TotalsOverflow) as exc:
        metrics.observe_log({InvalidDocument: "invalid", Forbidden: "forbidden",
                             LogConflict: "conflict", TotalsOverflow: "conflict"}[type(exc)])
        raise
    metrics.observe_log("created" if result.created else "unchanged")
    answer = LogAcceptedPublic(log_id=result.log_id, vehicle_id=result.vehicle_id,
                               status="created" if result.created else "unchanged")
    return JSONResponse(answer.model_dump(), status_code=201 if result.created else 200)


def erased_public(e: Erased) -> ErasedPublic:
    return ErasedPublic(vehicle_id=e.vehicle_id, deleted_logs=len(e.log_ids),
                        log_ids=list(e.log_ids), logs_left=e.logs_left)


@router.delete(
    "/logs/{log_id:path}", response_model=ErasedPublic,
    summary="Erase a stored log (admin)",
    description=(
        "Removes the log and recomputes its customer's totals and histograms from the "
        "logs left, exactly as if it had never been posted; every worker's ranking "
        "reflects it at once. A customer left without logs is erased (no vehicle_id is "
        "kept). 404 if no such log is stored. Posting the log again later stores it as a "
        "new upload (201)."),
    responses=errors(403, 404))
def erase_log(log_id: str, _: AdminDep, db: DatabaseDep) -> ErasedPublic:
    if not 0 < len(log_id) <= 200 or "\x00" in log_id:
        raise NotFound(f"no log {log_id[:200]!r} is stored")
    return erased_public(delete_log(db, log_id))

"""``GET /`` and ``GET /dashboard/...``: the browser dashboard's static files.

The page holds no data, so these routes need no token; every fetch the
page's script makes to ``/v1`` sends the analyst token the user typed in.
Each answer carries a Content-Security-Policy that allows this origin only
(:data:`fleet.dashboard.CONTENT_SECURITY_POLICY`). The routes are left out
of the OpenAPI document: they are not part of the JSON API.

Imports FastAPI/Starlette and :mod:`fleet`.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path
from fastapi.responses import RedirectResponse, Response

from fleet.dashboard import CONTENT_SECURITY_POLICY, read_static

__all__ = ["HEADERS", "router"]

router = APIRouter(include_in_schema=False)

HEADERS = {
    "Content-Security-Policy": CONTENT_SECURITY_POLICY,
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
    # revalidate on every load, so an upgraded service never runs a stale script
    "Cache-Control": "no-cache",
}


@router.api_route("/", methods=["GET", "HEAD"])
def root() -> RedirectResponse:
    return RedirectResponse("dashboard/", status_code=307, headers=HEADERS)


@router.api_route("/dashboard", methods=["GET", "HEAD"])
def dashboard_no_slash() -> RedirectResponse:
    return RedirectResponse("dashboard/", status_code=307, headers=HEADERS)


@router.api_route("/dashboard/", methods=["GET", "HEAD"])
def index() -> Response:
    return _file("index.html")


@router.api_route("/dashboard/{name}", methods=["GET", "HEAD"])
def static(name: Annotated[str, Path(max_length=100)]) -> Response:
    return _file(name)


def _file(name: str) -> Response:
    f = read_static(name)  # NotFound -> 404 (fleet.api.errors)
    return Response(f.content, media_type=f.media_type, headers=HEADERS)

"""The dashboard's static files without a browser: served, typed, CSP, redirects, no data.

The browser test (test_dashboard_browser.py) drives the page itself; these
check the HTTP side on both databases: every file the page references is
served with its type and the Content-Security-Policy that allows only
'self', nothing is loaded from another origin, and without an analyst token
the page shows no fleet data because the API gives none.
"""

from __future__ import annotations

import re

import pytest

from fleet.dashboard import CONTENT_SECURITY_POLICY, read_static, static_names
from fleet.errors import NotFound
from fleet.testing import make_log

from ..api.test_logs import post

TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
         ".css": "text/css; charset=utf-8", ".svg": "image/svg+xml"}


def referenced(name: str, text: str) -> set[str]:
    """Files a page or module refers to: src/href attributes and ES module imports."""
    if name.endswith(".html"):
        refs = set(re.findall(r'(?:src|href)="([^"]+)"', text))
        return {r for r in refs if not r.startswith("../")}  # ../docs is the API's page
    if name.endswith(".js"):
        return set(re.findall(r'^\s*(?:import|export)[^;]*?from\s+"\./([^"]+)"', text, re.M))
    return set()


def test_root_and_bare_path_redirect_to_the_dashboard(client) -> None:
    for path in ("/", "/dashboard"):
        r = client.get(path, follow_redirects=False)
        assert r.status_code == 307
        # relative, so the redirect also works behind a proxy that adds a prefix
        assert r.headers["location"] == "dashboard/"
    r = client.get("/")
    assert r.status_code == 200 and r.url.path == "/dashboard/"


def test_every_referenced_file_is_served_with_its_type_and_csp(client) -> None:
    r = client.get("/dashboard/")
    assert r.status_code == 200
    assert r.headers["content-type"] == TYPES[".html"]
    seen, todo = set(), {"index.html"}
    while todo:
        name = todo.pop()
        seen.add(name)
        r = client.get(f"/dashboard/{name}")
        assert r.status_code == 200, name
        assert r.headers["content-type"] == TYPES[name[name.rfind("."):]], name
        assert r.headers["content-security-policy"] == CONTENT_SECURITY_POLICY
        assert r.headers["x-content-type-options"] == "nosniff"
        todo |= referenced(name, r.text) - seen
    # the page, its four modules, the style sheet and the icon; nothing unreferenced
    assert seen == {"index.html", "dashboard.js", "api.js", "dom.js", "heatmap.js", "dashboard.css",
                    "favicon.svg"}
    assert set(static_names()) == seen
    assert client.head("/dashboard/dashboard.js").status_code == 200


def test_csp_allows_only_this_origin() -> None:
    directives = dict(d.strip().split(" ", 1) for d in CONTENT_SECURITY_POLICY.split(";"))
    assert directives["default-src"] == "'self'"  # scripts, styles, fetches: this origin
    assert directives["object-src"] == "'none'" and directives["frame-ancestors"] == "'none'"
    assert "unsafe-inline" not in CONTENT_SECURITY_POLICY
    assert "unsafe-eval" not in CONTENT_SECURITY_POLICY


def test_nothing_comes_from_another_origin_and_no_inline_script() -> None:
    for name in static_names():
        text = read_static(name).content.decode()
        # the only absolute URL allowed is the SVG namespace (an identifier, never fetched)
        urls = set(re.findall(r"(?:https?:)?//[A-Za-z0-9.-]+\.[a-z]{2,}[^\s\"')]*", text))
        assert urls <= {"http://www.w3.org/2000/svg"}, (name, urls)
        if name.endswith(".html"):
            assert re.findall(r"<script(?![^>]*\bsrc=)[^>]*>", text) == []  # no inline script
            # no inline style or on* handler attributes either (the CSP would block them)
            assert re.findall(r"\s(?:style|on[a-z]+)\s*=", text) == []


def test_unknown_files_and_paths_outside_the_folder_are_404(client) -> None:
    for path in ("/dashboard/nope.js", "/dashboard/__init__.py", "/dashboard/..%2Fapp.py",
                 "/dashboard/static", "/dashboard/../fleet/app.py"):
        r = client.get(path)
        assert r.status_code == 404, path
        assert "dashboard.js" not in r.text
    with pytest.raises(NotFound, match="open /dashboard/"):
        read_static("../__init__.py")


def test_the_page_holds_no_data_and_the_api_gives_none_without_a_token(client, tokens) -> None:
    assert post(client, make_log("bike-1", 0, 60), tokens.bike1).status_code == 201
    page = "".join(client.get(f"/dashboard/{n}").text for n in static_names())
    assert "bike-1" not in page
    for path in ("/v1/customers", "/v1/customers/bike-1", "/v1/ranking?load=fz_front_n",
                 "/v1/damage-matrices", "/v1/customers/bike-1/profile"):
        r = client.get(path)
        assert r.status_code == 401, path
        assert r.headers["www-authenticate"] == "Bearer"
        assert "bike-1" not in r.text
        # a vehicle token is refused with a message naming the scope the page needs
        r = client.get(path, headers=tokens.bike1)
        assert r.status_code == 403 and "analyst" in r.json()["message"], path
    assert client.get("/v1/customers", headers=tokens.analyst).json()["customers"][0][
        "vehicle_id"] == "bike-1"


def test_dashboard_routes_are_not_in_the_openapi_document(client) -> None:
    paths = client.get("/openapi.json").json()["paths"]
    assert all(p.startswith("/v1/") for p in paths), sorted(paths)
    assert "/v1/ranking" in paths

"""/docs: Swagger UI from the package, with a Content-Security-Policy, nothing from the internet.

Over HTTP: the page and everything it references come from the service (relative
URLs, no scheme, no other host), each answer carries the CSP, no script is inline,
/redoc (ReDoc and Google Fonts from CDNs in FastAPI) is gone, and
MOTOPROFILE_DOCS=0 turns the page off. In Debian's headless Chromium (skipped
without one, as the dashboard's browser test): the page renders the API's
operations, every request it makes goes to the service, and the CSP reports no
violation. A screenshot goes to $MOTOPROFILE_ARTIFACTS/docs.png.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import pytest

from fleet.api.docs import ASSETS, CONTENT_SECURITY_POLICY
from fleet.settings import Settings
from fleet.testing import serve_sqlite

from ..conftest import make_client

CHROMIUM = os.environ.get("MOTOPROFILE_CHROMIUM", "/usr/bin/chromium")


def _refs(html: str) -> list[str]:
    return re.findall(r'(?:src|href)="([^"]*)"', html)


def test_docs_load_nothing_from_another_origin(client) -> None:
    r = client.get("/docs")
    assert r.status_code == 200 and r.headers["content-type"] == "text/html; charset=utf-8"
    assert r.headers["content-security-policy"] == CONTENT_SECURITY_POLICY
    html = r.text
    assert "://" not in html and "//" not in html.replace("<!doctype html>", "")
    # every script is a file of this service, none inline
    scripts = re.findall(r"<script([^>]*)>(.*?)</script>", html, re.S)
    assert scripts and all('src="' in attrs and body.strip() == "" for attrs, body in scripts)
    refs = _refs(html)
    assert sorted(refs) == sorted(["docs/favicon-32x32.png", "docs/swagger-ui.css",
                                   "docs/swagger-ui-bundle.js", "docs/init.js"])
    for ref in refs:
        asset = client.get(f"/{ref}")
        assert asset.status_code == 200, ref
        assert asset.headers["content-security-policy"] == CONTENT_SECURITY_POLICY
        assert asset.headers["x-content-type-options"] == "nosniff"
        name = ref.removeprefix("docs/")
        assert asset.headers["content-type"] == ASSETS.get(name, "text/javascript; "
                                                                 "charset=utf-8")
    init = client.get("/docs/init.js").text
    assert "://" not in init and 'url: "openapi.json"' in init and "validatorUrl: null" in init
    assert client.get("/openapi.json").status_code == 200
    # the CSP allows this origin only (and data: images), never a host or a wildcard
    assert "*" not in CONTENT_SECURITY_POLICY and "http" not in CONTENT_SECURITY_POLICY
    assert "unsafe-inline" not in CONTENT_SECURITY_POLICY


def test_no_redoc_no_oauth_page_no_other_files(client) -> None:
    for path in ("/redoc", "/docs/oauth2-redirect", "/docs/index.html",
                 "/docs/swagger-ui-bundle.js.map", "/docs/..%2Fpyproject.toml"):
        assert client.get(path).status_code == 404, path


def test_docs_can_be_turned_off(database) -> None:
    with make_client(database, docs=False) as c:
        assert c.get("/docs").status_code == 404
        assert c.get("/docs/swagger-ui-bundle.js").status_code == 404
        assert c.get("/openapi.json").status_code == 200  # the API still describes itself
    assert Settings.from_env({"MOTOPROFILE_DOCS": "0"}, database_url="sqlite:///x").docs is False
    assert Settings.from_env({}, database_url="sqlite:///x").docs is True


@pytest.mark.skipif(not os.access(CHROMIUM, os.X_OK), reason=f"no Chromium at {CHROMIUM}")
def test_docs_in_a_browser(tmp_path: Path) -> None:
    playwright_api = pytest.importorskip("playwright.sync_api",
                                         reason="playwright is not installed")
    with serve_sqlite(tmp_path) as (url, _db), playwright_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True)
        page = browser.new_page(viewport={"width": 1366, "height": 900})
        requests: list[str] = []
        problems: list[str] = []
        page.on("request", lambda req: requests.append(req.url))
        page.on("pageerror", lambda e: problems.append(f"script error: {e}"))

        def console(m: Any) -> None:
            if m.type == "error" or "Content Security Policy" in m.text:
                problems.append(f"console {m.type}: {m.text}")

        page.on("console", console)
        page.goto(f"{url}/docs")
        page.wait_for_selector('[data-path="/v1/logs"]', timeout=30_000)
        page.click('[data-path="/v1/ranking"]')  # an operation opens (Swagger UI runs)
        page.wait_for_selector("text=nearest-rank", timeout=30_000)
        shot = Path(os.environ.get("MOTOPROFILE_ARTIFACTS") or tmp_path) / "docs.png"
        shot.parent.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(shot), full_page=False)
        browser.close()
    assert problems == []
    assert requests and all(r.startswith(url + "/") or r.startswith("data:")
                            for r in requests), requests
    assert f"{url}/openapi.json" in requests

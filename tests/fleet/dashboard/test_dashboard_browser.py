"""The dashboard in a real browser: Debian's headless Chromium driven by Playwright.

A real server (uvicorn in a thread) on SQLite, seeded through the API: six
vehicles post logs of different lengths with their vehicle tokens, an admin
puts the thesis' Table 4.6 (vertical) and a lateral triangle matrix. With an
analyst token the page must name, in its highlighted ranking row, the same
design-relevant customer as GET /v1/ranking, for P95 and after the
percentile is changed to P50 (nearest rank over 6 customers: the largest
score, then the third smallest, so the highlight must move); a customer's heat maps
must have one cell per histogram cell, coloured exactly where the API's
counts are non-zero; a wrong token and a vehicle token must get the message
that names the analyst scope. A full-page screenshot goes to
$MOTOPROFILE_ARTIFACTS/dashboard.png (a pytest temporary folder when unset).
The browser is Debian's chromium (.ci/setup.d/50-chromium.sh installs it);
Playwright never downloads one. SQLite is enough here: the API is tested on
both databases elsewhere.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest

from fleet.db.engine import Database
from fleet.services.auth import create_token
from fleet.testing import make_log, serve_sqlite
from onboard.classified_log import to_json_dict
from onboard.damage_matrix import DamageMatrix
from onboard.damage_matrix import to_json_dict as matrix_json

from ...onboard.test_damage_matrix import TABLE_4_6, lateral_values

CHROMIUM = os.environ.get("MOTOPROFILE_CHROMIUM", "/usr/bin/chromium")
BIKES = [f"bike-{k:02d}" for k in range(1, 6)]
ODD = "o'neil 7"  # a vehicle_id that needs URL encoding and shell quoting
VEHICLES = [*BIKES, ODD]
CREATE = "motoprofile fleet token create --scope analyst"
# a max matrix of fz_front_n that weighs class A most: another design-relevant customer
MAX_VALUES = [[None if x is None else (100.0 if i == 0 else 1.0) for x in row]
              for i, row in enumerate(TABLE_4_6)]

playwright_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
if not os.access(CHROMIUM, os.X_OK):
    pytest.skip(f"no Chromium at {CHROMIUM}: install Debian's chromium (.ci/setup.d/"
                "50-chromium.sh does) or point MOTOPROFILE_CHROMIUM at one",
                allow_module_level=True)


class Fleet:
    """The running service: its URL, tokens and an httpx client for the API's answers."""

    def __init__(self, url: str, db: Database) -> None:
        self.url = url
        self.analyst = create_token(db, "analyst").token
        self.admin = create_token(db, "admin").token
        self.vehicle = {v: create_token(db, "vehicle", v).token for v in VEHICLES}
        self.http = httpx.Client(base_url=url, timeout=10.0)

    def api(self, path: str, **params: Any) -> Any:
        r = self.http.get(path, params=params,
                          headers={"Authorization": f"Bearer {self.analyst}"})
        assert r.status_code == 200, r.text
        return r.json()

    def seed(self) -> None:
        logs = [make_log(ODD, 0, 60, seed=1)]
        for k, vehicle in enumerate(BIKES, start=1):  # bike-0k: k logs of 120 + 40 k s
            logs += [make_log(vehicle, i, 120 + 40 * k, seed=10 * k + i) for i in range(k)]
        for log in logs:
            r = self.http.post("/v1/logs", content=json.dumps(to_json_dict(log)),
                               headers={"Authorization": f"Bearer {self.vehicle[log.vehicle_id]}",
                                        "Content-Type": "application/json"})
            assert r.status_code == 201, r.text
        for m in (DamageMatrix.from_array("fz_front_n", "vertical", TABLE_4_6,
                                          source="thesis Table 4.6"),
                  DamageMatrix.from_array("fy_front_n", "lateral", lateral_values(),
                                          source="test triangle"),
                  DamageMatrix.from_array("fx_front_n", "longitudinal",
                                          np.abs(np.linspace(-1.0, 1.0, 11))[:, None]
                                          * np.ones((11, 12)) + 0.1,
                                          source="test braking and acceleration"),
                  # the max series of the same load, put last: the ranking stays median
                  DamageMatrix.from_array("fz_front_n", "vertical", MAX_VALUES,
                                          statistic="max", source="test max")):
            r = self.http.put(f"/v1/damage-matrices/{m.load}", json=matrix_json(m),
                              headers={"Authorization": f"Bearer {self.admin}"})
            assert r.status_code == 201, r.text


@pytest.fixture(scope="module")
def fleet(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Fleet]:
    with serve_sqlite(tmp_path_factory.mktemp("dashboard")) as (url, db):
        f = Fleet(url, db)
        f.seed()
        yield f
        f.http.close()
    db.dispose()


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    with playwright_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True)
        yield b
        b.close()


@pytest.fixture
def page(browser: Any) -> Iterator[Any]:
    """A fresh tab at a laptop's size that fails the test on any script or CSP error."""
    context = browser.new_context(viewport={"width": 1366, "height": 768},
                                  accept_downloads=True)
    p = context.new_page()
    problems: list[str] = []
    p.on("pageerror", lambda e: problems.append(f"script error: {e}"))
    p.on("console", lambda m: problems.append(f"console {m.type}: {m.text}")
         if m.type == "error" and "401" not in m.text and "403" not in m.text else None)
    yield p
    context.close()
    assert problems == []


def connect(page: Any, url: str, token: str) -> None:
    page.goto(f"{url}/")  # the redirect to /dashboard/
    assert page.url == f"{url}/dashboard/"
    page.fill("#token", token)
    page.click("#connect")


def highlighted(page: Any, load: str, percentile: str) -> str:
    """The vehicle of the highlighted row once the ranking for ``percentile`` is drawn."""
    row = page.wait_for_selector(f'.ranking[data-load="{load}"][data-percentile="{percentile}"]'
                                 " tr.design-relevant")
    marked = page.locator(f'.ranking[data-load="{load}"] tr.design-relevant')
    assert marked.count() == 1  # exactly one row is highlighted per load
    return str(row.get_attribute("data-vehicle"))


def test_ranking_highlights_the_customer_the_api_names(page: Any, fleet: Fleet) -> None:
    connect(page, fleet.url, fleet.analyst)
    want = {}
    for p in (95, 50):
        doc = fleet.api("/v1/ranking", load=["fz_front_n", "fy_front_n"], percentile=p)
        want[p] = {r["load"]: r["design_relevant"]["vehicle_id"] for r in doc["rankings"]}
        assert all(r["customer_count"] == len(VEHICLES) for r in doc["rankings"])
    # nearest rank over 6: P95 -> ordinal 6 (the top score), P50 -> ordinal 3 (rank 4)
    assert want[95]["fz_front_n"] != want[50]["fz_front_n"]
    for load in ("fz_front_n", "fy_front_n"):
        assert highlighted(page, load, "95") == want[95][load]
    page.fill("#percentile", "50")
    page.dispatch_event("#percentile", "change")
    for load in ("fz_front_n", "fy_front_n"):
        assert highlighted(page, load, "50") == want[50][load]
    design = page.locator('.ranking[data-load="fz_front_n"] tr.design-relevant td').nth(0)
    rank = fleet.api("/v1/ranking", load="fz_front_n", percentile=50)["design_relevant"]["rank"]
    n = len(VEHICLES)
    assert design.inner_text() == str(rank) == str(n - math.ceil(0.5 * n) + 1)
    # the token stays in this tab's sessionStorage: a reload needs no new entry
    page.reload()
    assert highlighted(page, "fz_front_n", "95") == want[95]["fz_front_n"]


def test_the_ranking_uses_the_median_and_the_chosen_statistic(page: Any, fleet: Fleet) -> None:
    connect(page, fleet.url, fleet.analyst)
    block = '.ranking[data-load="fz_front_n"]'
    page.wait_for_selector(f'{block}[data-statistic="median"] tr.design-relevant')
    designs = {s: fleet.api("/v1/ranking", load="fz_front_n", statistic=s)["design_relevant"]
               for s in ("median", "max")}
    assert designs["median"] != designs["max"]  # so the page must really switch
    for statistic in ("median", "max"):
        if statistic != "median":
            page.select_option("#statistic", statistic)
        row = page.wait_for_selector(f'{block}[data-statistic="{statistic}"] tr.design-relevant')
        want = fleet.api("/v1/ranking", load="fz_front_n", statistic=statistic)
        assert want["statistic"] == statistic
        assert row.get_attribute("data-vehicle") == want["design_relevant"]["vehicle_id"]
        score = page.locator(f"{block} tr.design-relevant td").nth(2).get_attribute("title")
        assert float(str(score)) == want["design_relevant"]["damage_score"]
        assert f"({statistic})" in page.inner_text(f"{block} .meta")
    # the loads of the chosen statistic only: fy_front_n has no max matrix
    assert page.locator('#loads input[value="fy_front_n"]').count() == 0
    # every stored series is listed, with its statistic
    stats = page.locator('#matrices tr[data-load="fz_front_n"]').evaluate_all(
        "rs => rs.map(r => r.dataset.statistic)")
    assert stats == ["median", "max"]


def test_customer_heat_maps_profile_and_screenshot(page: Any, fleet: Fleet,
                                                  tmp_path_factory: pytest.TempPathFactory
                                                  ) -> None:
    connect(page, fleet.url, fleet.analyst)
    # an id with a quote and a space: fetched URL-encoded, quoted for the shell
    page.click(f"#customers tr[data-vehicle=\"{ODD}\"] button.link")
    page.wait_for_selector(f"#customer-detail[data-vehicle=\"{ODD}\"]")
    assert page.inner_text("#customer-title") == f"Customer {ODD}"
    assert page.input_value("#replay-command") == (
        f"motoprofile replay track --fleet {fleet.url} --customer 'o'\\''neil 7' "
        "-o track-o_neil_7")
    vehicle = highlighted(page, "fz_front_n", "95")
    page.click('.ranking[data-load="fz_front_n"] tr.design-relevant button.link')
    page.wait_for_selector(f'#customer-detail[data-vehicle="{vehicle}"] #map-lateral rect.cell')
    detail = fleet.api(f"/v1/customers/{vehicle}")
    for kind, shape in (("vertical", (8, 12)), ("lateral", (12, 12)),
                        ("longitudinal", (11, 12))):
        cells = page.locator(f"#map-{kind} rect.cell")
        assert cells.count() == shape[0] * shape[1]
        coloured = cells.evaluate_all(
            "cs => cs.map(c => [+c.dataset.row, +c.dataset.col, c.getAttribute('fill')])")
        counts = detail["histograms"][kind]["counts"]
        zero = {fill for i, j, fill in coloured if counts[i][j] == 0}
        assert len(zero) == 1  # every empty cell in the one grey
        nonzero = [(i, j) for i, j, fill in coloured if fill not in zero]
        assert nonzero == [(i, j) for i in range(shape[0]) for j in range(shape[1])
                           if counts[i][j] > 0] != []
        title = cells.nth(0).locator("title").text_content().replace(",", "")
        assert title.endswith(f": {counts[0][0]} s")
    # Table 4.6's null cells are hatched as "not service load" in the matrix view
    page.click('#matrices tr[data-load="fz_front_n"] button.link')
    nulls = sum(v is None for row in TABLE_4_6 for v in row)
    page.wait_for_selector("#map-matrix svg[data-kind=matrix]")
    assert page.locator("#map-matrix rect.cell.null").count() == nulls
    assert page.locator("#map-matrix rect.cell").count() == 96
    assert "not service load" in (page.locator("#map-matrix .legend").text_content() or "")
    # the profile downloads with the token, as <vehicle_id>-profile.json
    with page.expect_download() as info:
        page.click("#download")
    download = info.value
    assert download.suggested_filename == f"{vehicle}-profile.json"
    profile = json.loads(Path(download.path()).read_text())
    assert profile["schema"] == "motoprofile.customer-profile/1"
    assert profile["vehicle_id"] == vehicle
    assert page.input_value("#replay-command") == (
        f"motoprofile replay track --fleet {fleet.url} --customer {vehicle} -o track-{vehicle}")
    page.hover("#map-vertical rect.cell >> nth=14")
    assert page.inner_text("#map-vertical .readout").startswith("Class B, 15 m/s: ")
    page.hover("#map-longitudinal rect.cell >> nth=13")  # row 1: -0.8 g, 10 m/s
    assert page.inner_text("#map-longitudinal .readout").startswith("Braking 0.8 g, 10 m/s: ")
    # the design-relevant customer of each kind, as the API names it (issue 20)
    for kind, load in (("vertical", "fz_front_n"), ("lateral", "fy_front_n"),
                       ("longitudinal", "fx_front_n")):
        want = fleet.api("/v1/ranking", load=load, percentile=95)["design_relevant"]
        item = page.wait_for_selector(f'.design-per-kind li[data-kind="{kind}"]')
        assert item.get_attribute("data-vehicle") == want["vehicle_id"]
    folder = Path(os.environ.get("MOTOPROFILE_ARTIFACTS")
                  or tmp_path_factory.mktemp("artifacts"))
    folder.mkdir(parents=True, exist_ok=True)
    shot = folder / "dashboard.png"
    page.screenshot(path=str(shot), full_page=True)
    assert shot.stat().st_size > 10_000
    print(f"dashboard screenshot: {shot}")


@pytest.mark.parametrize("who", ["unknown", "vehicle"])
def test_a_token_without_the_analyst_scope_gets_the_message(page: Any, fleet: Fleet,
                                                            who: str) -> None:
    token = "mpf_not-a-token" if who == "unknown" else fleet.vehicle[VEHICLES[0]]
    connect(page, fleet.url, token)
    message = page.wait_for_selector("#message.auth-error")
    text = message.inner_text()
    assert CREATE in text and "analyst" in text
    assert ("401" if who == "unknown" else "403") in text
    assert page.locator(".ranking").count() == 0  # no data shown
    assert page.locator("#customers tbody tr").count() == 0

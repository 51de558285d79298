"""Health, metrics, OpenAPI, CORS, settings and the migrations."""

from __future__ import annotations

import pytest
from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext

from fleet.db.engine import normalise_url
from fleet.db.migrate import head_revision
from fleet.db.models import Base
from fleet.errors import FleetConfigError
from fleet.settings import Settings

from .conftest import make_client


def test_migrations_match_the_models(database) -> None:
    with database.engine.connect() as conn:
        assert compare_metadata(MigrationContext.configure(conn), Base.metadata) == []


def test_health_and_metrics(client, tokens) -> None:
    r = client.get("/v1/health")
    assert r.status_code == 200 and r.json()["status"] == "ok"
    assert r.json()["schema_revision"] == r.json()["expected_revision"] == head_revision()
    client.get("/v1/customers", headers=tokens.analyst)
    client.get("/v1/customers", headers={})
    m = client.get("/v1/metrics")
    assert m.status_code == 200 and m.headers["content-type"].startswith("text/plain")
    assert 'motoprofile_http_requests_total{method="GET",route="/v1/customers",status="401"} 1' \
        in m.text
    assert "motoprofile_customers 0" in m.text
    assert 'le="+Inf"' in m.text
    # no warm-up configured here: the ranking cache is empty and says so
    assert "motoprofile_ranking_cache_customers 0" in m.text
    assert "motoprofile_ranking_warmup_seconds NaN" in m.text


def test_openapi_document(client) -> None:
    doc = client.get("/openapi.json").json()
    post = doc["paths"]["/v1/logs"]["post"]
    body = post["requestBody"]["content"]["application/json"]
    assert body["example"]["schema"] == "motoprofile.classified-log/1"
    assert {"200", "201", "401", "403", "409", "413", "422", "429"} <= set(post["responses"])
    assert "nearest-rank" in doc["paths"]["/v1/ranking"]["get"]["description"]
    assert "HTTPBearer" in doc["components"]["securitySchemes"]


def test_cors_off_unless_configured(database) -> None:
    pre = {"Origin": "https://ui.example", "Access-Control-Request-Method": "GET"}
    with make_client(database) as c:
        r = c.options("/v1/customers", headers=pre)
        assert "access-control-allow-origin" not in r.headers
    with make_client(database, cors_origins=("https://ui.example",)) as c:
        r = c.options("/v1/customers", headers=pre)
        assert r.headers["access-control-allow-origin"] == "https://ui.example"


def test_settings_from_env(tmp_path) -> None:
    s = Settings.from_env({"MOTOPROFILE_DATA_DIR": str(tmp_path), "MOTOPROFILE_UPLOAD_MAX_BYTES":
                           "2048", "MOTOPROFILE_CORS_ORIGINS": "a, b", "MOTOPROFILE_STORE_GPS":
                           "yes", "MOTOPROFILE_RATE_LIMIT_PER_S": "0"})
    assert s.database_url == f"sqlite:///{tmp_path}/fleet.sqlite3"
    assert s.upload_max_bytes == 2048 and s.cors_origins == ("a", "b") and s.store_gps
    assert Settings.from_env({}, database_url="sqlite:///x").database_url == "sqlite:///x"
    with pytest.raises(FleetConfigError, match="not a number"):
        Settings.from_env({"MOTOPROFILE_UPLOAD_MAX_BYTES": "lots"})
    with pytest.raises(FleetConfigError, match="SYNCHRONOUS"):
        Settings.from_env({"MOTOPROFILE_SQLITE_SYNCHRONOUS": "off"})


def test_database_urls() -> None:
    assert normalise_url("postgresql://u:p@h/db").drivername == "postgresql+psycopg"
    assert normalise_url("postgres://u:p@h/db").drivername == "postgresql+psycopg"
    for bad in ("sqlite://", "sqlite:///:memory:", "mysql://h/db", "::"):
        with pytest.raises(FleetConfigError):
            normalise_url(bad)


def test_openapi_examples_are_accepted(client, tokens) -> None:
    doc = client.get("/openapi.json").json()
    log = doc["paths"]["/v1/logs"]["post"]["requestBody"]["content"]["application/json"]
    assert client.post("/v1/logs", json=log["example"], headers=tokens.admin).status_code == 201
    put = doc["paths"]["/v1/damage-matrices/{load}"]["put"]
    matrix = put["requestBody"]["content"]["application/json"]["schema"]["examples"][0]
    r = client.put("/v1/damage-matrices/fz_front_n", json=matrix, headers=tokens.admin)
    assert r.status_code == 201, r.text


def test_the_shipped_openapi_example_has_the_shape_make_log_builds() -> None:
    # Issue 19 item 2: production code runs no test helper, so the example is a
    # file in the package (test_openapi_examples_are_accepted posts it). It must
    # keep the shape of a log the test helper builds today, so a new field shows
    # up here (regenerate: fleet.testing.make_log("bike-0042", 0, n_seconds=3,
    # curve_every_s=1000) through onboard.classified_log.to_json_dict).
    from fleet.api.logs import example_log
    from fleet.testing import make_log
    from onboard.classified_log import to_json_dict

    shipped = example_log()
    fresh = to_json_dict(make_log("bike-0042", 0, n_seconds=3, curve_every_s=1000))
    assert set(shipped) == set(fresh)
    assert set(shipped["histograms"]) == set(fresh["histograms"])
    assert set(shipped["seconds"][0]) == set(fresh["seconds"][0])
    assert shipped["schema"] == fresh["schema"] and shipped["vehicle_id"] == "bike-0042"

"""Schemathesis against the OpenAPI document: no 5xx, answers conform to the schema.

Runs on a throwaway SQLite and PostgreSQL database with one stored log and matrix, as an
admin (every route is reachable). ``positive_data_acceptance`` is left out:
the OpenAPI schema of a classified log cannot say every rule of the onboard
validator (e.g. that the histograms match the records), so a body that fits
the schema may rightly get 422. ``DELETE /v1/tokens/{id}`` is left out so
the fuzzer cannot revoke its own token.
"""

from __future__ import annotations

import os
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

warnings.filterwarnings("ignore", category=DeprecationWarning)
import schemathesis  # noqa: E402
from schemathesis.checks import not_a_server_error  # noqa: E402
from schemathesis.specs.openapi.checks import (  # noqa: E402
    content_type_conformance,
    response_schema_conformance,
    status_code_conformance,
)

from fleet.api.deps import get_database  # noqa: E402
from fleet.app import create_app  # noqa: E402
from fleet.services.auth import authenticate, create_token  # noqa: E402
from fleet.services.ingest import ingest_log  # noqa: E402
from fleet.services.matrices import put_matrix  # noqa: E402
from fleet.settings import Settings  # noqa: E402
from fleet.testing import make_log  # noqa: E402
from onboard.damage_matrix import DamageMatrix, to_json_dict  # noqa: E402

from .api.test_logs import body  # noqa: E402
from .conftest import module_database  # noqa: E402


@pytest.fixture(scope="module", params=["sqlite", "postgresql"])
def api(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory):
    db = module_database(request, tmp_path_factory)
    token = create_token(db, "admin").token
    ingest_log(db, body(make_log("bike-0042", 0, 30)), authenticate(db, token))
    put_matrix(db, "fz_front_n", to_json_dict(DamageMatrix.from_array(
        "fz_front_n", "vertical", np.ones((8, 12)))))
    app = create_app(Settings(database_url="sqlite:////nonexistent/x.sqlite3",
                              rate_limit_per_s=0))
    app.dependency_overrides[get_database] = lambda: db
    yield app, token
    db.dispose()


def _labels() -> list[str]:
    # the operations, from an app whose database is never opened (the document needs none)
    app = create_app(Settings(database_url="sqlite:////nonexistent/x.sqlite3"))
    ops = (r.ok() for r in schemathesis.openapi.from_asgi("/openapi.json", app)
           .get_all_operations())
    return [op.label for op in ops if op.label != "DELETE /v1/tokens/{token_id}"]


@pytest.fixture(scope="module")
def api_schema(api):
    app, _ = api
    return schemathesis.openapi.from_asgi("/openapi.json", app)


# schemathesis' own pytest plugin does not run under pytest 9 yet; drive hypothesis directly
@pytest.mark.parametrize("label", _labels())
def test_api_conforms_to_its_openapi_document(label, api, api_schema) -> None:
    _, token = api
    strategy = api_schema.find_operation_by_label(label).as_strategy()

    @given(case=strategy)
    # derandomised: CI sees the same cases every run; FLEET_FUZZ_EXAMPLES=300 explores more
    @settings(max_examples=int(os.environ.get("FLEET_FUZZ_EXAMPLES", "30")), deadline=None,
              suppress_health_check=list(HealthCheck), database=None, derandomize=True)
    def check(case) -> None:
        case.call_and_validate(
            headers={"Authorization": f"Bearer {token}"},
            checks=[not_a_server_error, status_code_conformance, content_type_conformance,
                    response_schema_conformance])

    check()

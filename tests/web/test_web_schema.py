"""Fuzzing the API from its own OpenAPI schema: whatever arrives, no server error."""

import pytest
import schemathesis
from conftest import FAST_KDF, ROOMS, TEST_HOSTS, WardService
from hypothesis import HealthCheck, settings
from schemathesis.checks import content_type_conformance, not_a_server_error, status_code_conformance

from rdbot.web.accounts import open_accounts
from rdbot.web.app import create_app
from rdbot.web.sessions import LoginLimiter


def _app(tmp_dir):
    limiter = LoginLimiter(max_failures=10**9)  # let the fuzzer reach the credential checks
    return create_app(WardService(), open_accounts(tmp_dir, ROOMS, FAST_KDF), limiter=limiter,
                      allowed_hosts=TEST_HOSTS)


schema = schemathesis.pytest.from_fixture("web_schema")


@pytest.fixture(scope="module")
def web_schema(tmp_path_factory):
    app = _app(tmp_path_factory.mktemp("fuzz"))
    return schemathesis.openapi.from_asgi("/openapi.json", app)


@pytest.fixture(scope="module")
def staff_token(web_schema):
    from starlette.testclient import TestClient

    with TestClient(web_schema.app) as client:
        return client.post("/auth?role=staff", data={"user": "admin", "pass": "robot2024"}).json()["token"]


@schema.parametrize()
@settings(max_examples=25, deadline=None, suppress_health_check=list(HealthCheck))
def test_no_request_gets_a_server_error(case, staff_token):
    headers = None if case.path in ("/logout",) else {"Authorization": f"Bearer {staff_token}"}
    response = case.call_and_validate(
        headers=headers, checks=[not_a_server_error, status_code_conformance, content_type_conformance]
    )
    assert response.status_code < 500, response.text  # the checks above raise first; this says it plainly

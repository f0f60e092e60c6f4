"""Fuzzing the API from its own OpenAPI schema: whatever arrives, no server error; the schema says
exactly what the server takes: what it promises is accepted, what it rules out is refused with a 4xx."""

import pytest
import schemathesis
from hypothesis import HealthCheck, assume, settings
from schemathesis.checks import (
    allow_header_conformance,
    content_type_conformance,
    negative_data_rejection,
    not_a_server_error,
    positive_data_acceptance,
    status_code_conformance,
    unsupported_method,
)

from conftest import FAST_KDF, ROOMS, TEST_HOSTS, WardService
from rdbot.web.accounts import open_accounts
from rdbot.web.app import create_app
from rdbot.web.sessions import LoginLimiter

CHECKS = [not_a_server_error, status_code_conformance, content_type_conformance, positive_data_acceptance,
          negative_data_rejection, unsupported_method, allow_header_conformance]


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


def _breaks_a_stated_dependency(case) -> bool:
    """Positive cases OpenAPI cannot rule out: its operation's description states these pairings.

    /auth: the form's pair goes with `role` (user/pass for staff, room/pin for patients);
    /aruco: `range` and `bearing` come together. The server answers both with a 400.
    """
    if case.path == "/auth" and isinstance(case.body, dict) and isinstance(case.query, dict):
        pair = {"staff": {"user", "pass"}, "patient": {"room", "pin"}}.get(case.query.get("role"))
        return pair is not None and set(case.body) != pair
    if case.path == "/aruco" and isinstance(case.query, dict):
        return ("range" in case.query) != ("bearing" in case.query)
    return False


@schema.parametrize()
@settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
def test_the_server_takes_what_its_schema_states_and_refuses_the_rest(case, staff_token):
    meta = case.meta
    if meta is not None and meta.generation.mode.is_positive:
        assume(not _breaks_a_stated_dependency(case))
    headers = None if case.path in ("/logout",) else {"Authorization": f"Bearer {staff_token}"}
    response = case.call_and_validate(headers=headers, checks=CHECKS)
    assert response.status_code < 500, response.text  # the checks above raise first; this says it plainly

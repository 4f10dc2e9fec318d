"""Schemathesis against the app's own OpenAPI document: no 5xx, no off-schema response.

The app is made at import, over the real registry, with a tighter face budget
and timeout so that random parameters stay cheap; examples per operation are
bounded so the whole run takes about a minute on 2 cores. The one 5xx the API
documents, 503 with Retry-After for a build over the timeout, is allowed.
"""

import pytest
import schemathesis
from hypothesis import HealthCheck, settings
from schemathesis.checks import (
    content_type_conformance,
    not_a_server_error,
    response_headers_conformance,
    response_schema_conformance,
    status_code_conformance,
)

from service.app import create_app
from service.config import Settings

app = create_app(Settings(face_budget=200_000, request_timeout=2.0, build_pool="thread"))
schema = schemathesis.openapi.from_asgi("/openapi.json", app)


@schemathesis.check
def no_server_error_but_a_busy_build(ctx, response, case):
    """``not_a_server_error``, except the documented 503 that carries Retry-After."""
    if response.status_code == 503 and "retry-after" in response.headers:
        return None
    return not_a_server_error(ctx, response, case)


CHECKS = [
    no_server_error_but_a_busy_build,
    status_code_conformance,
    content_type_conformance,
    response_headers_conformance,
    response_schema_conformance,
]


@pytest.fixture(scope="module", autouse=True)
def _stop_builds():
    yield
    app.state.service.close()  # queued builds are cancelled, running ones finish


@schema.parametrize()
@settings(max_examples=30, deadline=None, suppress_health_check=list(HealthCheck))
def test_api_conforms_to_its_schema(case):
    case.call_and_validate(checks=CHECKS)

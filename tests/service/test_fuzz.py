"""Schemathesis against the app's own OpenAPI document: no 5xx, no off-schema response.

The app is made at import, over the real registry, with a tighter face budget
and timeout so that random parameters stay cheap; examples per operation are
bounded so the whole run takes about a minute on 2 cores.
"""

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

app = create_app(Settings(face_budget=200_000, request_timeout=5.0, build_pool="thread"))
schema = schemathesis.openapi.from_asgi("/openapi.json", app)

CHECKS = [
    not_a_server_error,
    status_code_conformance,
    content_type_conformance,
    response_headers_conformance,
    response_schema_conformance,
]


@schema.parametrize()
@settings(max_examples=30, deadline=None, suppress_health_check=list(HealthCheck))
def test_api_conforms_to_its_schema(case):
    case.call_and_validate(checks=CHECKS)

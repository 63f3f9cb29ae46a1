"""schemathesis against a real `sss serve`: generated requests for every operation of the OpenAPI, and no
server error, no undocumented status code or media type, every JSON answer as its schema says."""

import pytest
import schemathesis
from conftest import WRITE, serve_sss, stop_server
from hypothesis import HealthCheck, settings
from schemathesis.specs.openapi import checks

CHECKS = [checks.status_code_conformance, checks.content_type_conformance, checks.response_schema_conformance,
          checks.response_headers_conformance, checks.allow_header_conformance]


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    base, proc = serve_sss(tmp_path_factory.mktemp("kb"), "--query-timeout", 5)
    yield base
    stop_server(proc)


def _openapi() -> dict:
    from sss_kb.api import create_app

    return create_app().openapi()   # the document the server answers at /openapi.json


# HermiT's two reports take seconds a call; tests/test_api.py has their answers
schema = schemathesis.openapi.from_dict(_openapi()).exclude(path_regex="^/(consistency|ontology/check)$")


@pytest.mark.e2e
@pytest.mark.slow
@schema.parametrize()
@settings(max_examples=8, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
def test_generated_requests_get_documented_answers(case, served):
    from schemathesis.checks import not_a_server_error

    assert served   # the real server, started once for the module

    case.call_and_validate(base_url=served, headers=WRITE, checks=[not_a_server_error, *CHECKS])

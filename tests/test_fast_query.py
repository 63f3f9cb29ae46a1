"""GET /sparql answered before FastAPI's routing gives the same answers as the route, to the byte."""

import pytest
from conftest import TOKEN
from fastapi.testclient import TestClient
from hypothesis import given, settings
from hypothesis import strategies as st
from starlette.requests import Request

from sss_kb.api import create_app
from sss_kb.api.routers.sparql import _endpoint

READ = "sss-read-token"
LONG = "SELECT * WHERE { ?s ?p ?o } # " + "x" * 300
REQUESTS = [
    ({"query": "SELECT ?s WHERE { ?s a <https://w3id.org/sss/ontology#Building> } LIMIT 3"}, {}),
    ({"query": "SELECT ?c (COUNT(*) AS ?n) WHERE { ?s a ?c } GROUP BY ?c ORDER BY ?c LIMIT 5"},
     {"accept": "text/csv"}),
    ({"query": "ASK { ?s ?p ?o }"}, {"accept": "application/sparql-results+xml"}),
    ({"query": "ASK { ?s ?p ?o }"}, {"accept": "text/csv"}),                      # 406: an ASK has no CSV
    ({"query": "CONSTRUCT { ?s a ?c } WHERE { ?s a ?c } LIMIT 2"}, {"accept": "application/n-triples"}),
    ({"query": "SELECT * WHERE {"}, {}),                                          # 400, Oxigraph's message
    ({"query": LONG}, {}),                                                        # 413, over --max-query-chars
    ({"query": "SELECT * WHERE { SERVICE <http://127.0.0.1:9/x> { ?s ?p ?o } }"}, {}),   # 400, refused
    ({"query": "SELECT ?x WHERE { BIND (<rel> AS ?x) }"}, {"host": "kb.example.org:8443"}),  # the base IRI
    ({"query": "SELECT ?s WHERE { ?s ?p ?o } LIMIT 1", "default-graph-uri": "urn:nowhere"}, {}),
    ({"query": "SELECT ?s WHERE { ?s ?p ?o } LIMIT 1", "default-graph-uri": "not an iri"}, {}),
    ({}, {}),                                                                     # the service description
    ({"query": ""}, {}),
]


@pytest.fixture(scope="module")
def clients(tmp_path_factory):
    """One app with the fast path, one without, on copies of the same knowledge base."""
    import os
    from unittest import mock

    from sss_kb.demo import load_demo_scene
    from sss_kb.store import KnowledgeBase

    apps = {}
    for on in ("1", "0"):
        kb = KnowledgeBase()
        load_demo_scene(kb)
        with mock.patch.dict(os.environ, {"SSS_QUERY_FAST_PATH": on}):
            apps[on] = create_app(kb, max_query_chars=200, token=TOKEN, read_token=READ,
                                  cors_origins=("https://command-post.example",))
    assert any(m.cls.__name__ == "QueryFastPath" for m in apps["1"].user_middleware)
    assert not any(m.cls.__name__ == "QueryFastPath" for m in apps["0"].user_middleware)
    return {k: TestClient(v) for k, v in apps.items()}


def _answer(client, params, headers):
    r = client.get("/sparql", params=params, headers=headers)
    return r.status_code, r.headers.get("content-type"), r.headers.get("access-control-allow-origin"), r.content


@pytest.mark.parametrize("params, headers", REQUESTS)
@pytest.mark.parametrize("token", [READ, TOKEN, None, "wrong"])
def test_the_fast_path_answers_as_the_route_does(clients, params, headers, token):
    headers = {**headers, "origin": "https://command-post.example"}
    if token:
        headers["authorization"] = f"Bearer {token}"
    fast, routed = _answer(clients["1"], params, headers), _answer(clients["0"], params, headers)
    assert fast == routed
    if token in (READ, TOKEN) and params.get("query") and "LIMIT 3" in params["query"]:
        assert fast[0] == 200 and fast[2] == "https://command-post.example" and b"bindings" in fast[3]


@settings(max_examples=60, deadline=None)
@given(scheme=st.sampled_from(["http", "https"]),
       host=st.one_of(st.none(), st.from_regex(r"[a-z][a-z0-9.-]{0,20}(:[0-9]{1,5})?", fullmatch=True)),
       port=st.sampled_from([80, 443, 8000, None]),
       root=st.sampled_from(["", "/kb", "/kb/", "/a/b"]))
def test_the_base_iri_is_starlettes_base_url(scheme, host, port, root):
    scope = {"type": "http", "scheme": scheme, "server": ("10.1.2.3", port), "root_path": root,
             "path": "/sparql", "query_string": b"", "headers": [(b"host", host.encode())] if host else []}
    request = Request(scope)
    assert _endpoint(request, "/sparql") == str(request.base_url).rstrip("/") + "/sparql"

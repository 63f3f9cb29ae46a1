"""The HTTP API, served by uvicorn in a subprocess, next to a real Oxigraph server."""

import functools

import httpx
import pytest
import rdflib
import rdflib.compare
from conftest import BIN, TOKEN, WRITE, free_port, run_sss, serve_sss, start_server, stop_server

from sss_kb.demo import QUESTIONS
from sss_kb.vocab import SPARQL_PREFIXES, VERSION_IRI

SCENE = """@prefix sss: <https://w3id.org/sss/ontology#> .
@prefix data: <https://w3id.org/sss/data/> .
data:b9 a sss:ResidentialBuilding ; sss:hasDamageLevel sss:Collapsed ; sss:isChecked false .
"""


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    data = tmp_path_factory.mktemp("kb")
    run_sss("demo", "--example", "--no-check", data=data, check=True)
    base, proc = serve_sss(data, "--max-body-mb", 1)
    yield base
    stop_server(proc)


@pytest.fixture(scope="module")
def oxigraph_server(tmp_path_factory):
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    proc = start_server([str(BIN / "oxigraph"), "serve", "--location", str(tmp_path_factory.mktemp("oxi")),
                         "--bind", f"127.0.0.1:{port}", "--union-default-graph"], base + "/")
    yield base
    stop_server(proc)


def bindings(resp):
    assert resp.status_code == 200, resp.text
    doc = resp.json()
    return [{k: v["value"] for k, v in b.items()} for b in doc["results"]["bindings"]]


@pytest.mark.e2e
@pytest.mark.slow
def test_health(server):
    h = httpx.get(server + "/health").json()
    assert h["status"] == "ok" and h["ontology"] == VERSION_IRI and h["quads"] is None   # cheap for monitors
    assert httpx.get(server + "/health", params={"quads": "true"}).json()["quads"] > 2000


@pytest.mark.e2e
def test_sparql_protocol_get_post_and_form(server):
    q = SPARQL_PREFIXES + "SELECT ?b WHERE { ?b sss:hasDamageLevel sss:Collapsed }"
    got = bindings(httpx.get(server + "/sparql", params={"query": q}))
    assert {"b": "https://w3id.org/sss/data/building-2"} in got
    assert bindings(httpx.post(server + "/sparql", content=q,
                               headers={"content-type": "application/sparql-query"})) == got
    assert bindings(httpx.post(server + "/sparql", data={"query": q})) == got
    csv = httpx.get(server + "/sparql", params={"query": q}, headers={"accept": "text/csv"})
    assert csv.headers["content-type"].startswith("text/csv") and "building-2" in csv.text
    ask = httpx.get(server + "/sparql", params={"query": "ASK { ?s ?p ?o }"})
    assert ask.json()["boolean"] is True
    construct = httpx.get(server + "/sparql", params={"query": SPARQL_PREFIXES +
                          "CONSTRUCT { ?b a sss:Building } WHERE { ?b sss:hasDamageLevel ?d }"})
    assert construct.headers["content-type"].startswith("text/turtle")
    assert len(rdflib.Graph().parse(data=construct.text, format="turtle")) == 5


@pytest.mark.e2e
def test_bad_requests_are_refused_with_a_reason(server):
    r = httpx.get(server + "/sparql", params={"query": "SELECT ?x WHERE { ?x"})
    assert r.status_code == 400 and "SPARQL syntax error" in r.text
    assert httpx.get(server + "/sparql", params={"query": ""}).status_code == 400
    r = httpx.post(server + "/sparql", content="SELECT * {}", headers={"content-type": "text/plain"})
    assert r.status_code == 415
    big = "SELECT * WHERE { ?s ?p ?o } #" + "x" * (2 * 1024 * 1024)
    r = httpx.post(server + "/sparql", content=big, headers={"content-type": "application/sparql-query"})
    assert r.status_code == 413 and "limit" in r.text


@pytest.mark.e2e
def test_ingest_is_all_or_nothing_and_update_works(server):
    before = httpx.get(server + "/health", params={"quads": "true"}).json()["quads"]
    r = httpx.post(server + "/graphs", content=SCENE + "data:b10 a ", headers={"content-type": "text/turtle", **WRITE})
    assert r.status_code == 400 and r.json()["error"].startswith("request body:4: syntax error")
    assert httpx.get(server + "/health", params={"quads": "true"}).json()["quads"] == before
    r = httpx.post(server + "/graphs", params={"robot": "https://w3id.org/sss/data/uav-1"}, content=SCENE,
                   headers={"content-type": "text/turtle", **WRITE})
    assert r.status_code == 201, r.text
    graph = r.json()["graph"]
    listed = httpx.get(server + "/graphs").json()
    assert graph in listed["graphs"]
    assert any(i["g"] == graph and i["robot"].endswith("uav-1") for i in listed["ingests"])
    r = httpx.post(server + "/update", headers=WRITE, data={"update": SPARQL_PREFIXES +
                   "DELETE { GRAPH ?g { data:b9 sss:isChecked false } } "
                   "INSERT { GRAPH ?g { data:b9 sss:isChecked true } } "
                   "WHERE { GRAPH ?g { data:b9 sss:isChecked false } }"})
    assert r.status_code == 204
    got = bindings(httpx.get(server + "/sparql", params={"query": SPARQL_PREFIXES +
                   "SELECT ?c WHERE { data:b9 sss:isChecked ?c }"}))
    assert got == [{"c": "true"}]
    assert httpx.post(server + "/update", headers=WRITE, data={"update": "INSERT DATA {"}).status_code == 400


@pytest.mark.e2e
def test_ontology_and_export_endpoints(server):
    # on a busy machine the whole ontology as RDF/XML can take longer than httpx's 5 s default
    get = functools.partial(httpx.get, timeout=60)
    r = get(server + "/ontology")
    assert r.headers["content-type"] == "application/rdf+xml"
    owl = rdflib.Graph().parse(data=r.content, format="xml")
    assert len(owl) > 1000
    r = get(server + "/ontology", headers={"accept": "text/turtle, application/rdf+xml;q=0.5"})
    assert r.headers["content-type"].startswith("text/turtle")
    assert rdflib.compare.isomorphic(rdflib.Graph().parse(data=r.content, format="turtle"), owl)
    assert get(server + "/ontology", headers={"accept": "text/html"}).status_code == 406
    r = get(server + "/export", params={"format": "jsonld", "ontology": "false"})
    assert r.status_code == 200 and len(rdflib.Graph().parse(data=r.content, format="json-ld")) > 100
    assert get(server + "/export", params={"format": "docx"}).status_code == 400


@pytest.mark.e2e
def test_same_answers_as_a_real_oxigraph_server(server, oxigraph_server):
    """Our export loads into a stock Oxigraph server, and both endpoints answer the demo questions alike."""
    nq = httpx.get(server + "/export", params={"format": "nq"})
    r = httpx.post(oxigraph_server + "/store", content=nq.content, headers={"content-type": "application/n-quads"})
    assert r.status_code in (200, 201, 204), r.text
    for _, sparql in QUESTIONS:
        q = SPARQL_PREFIXES + sparql
        ours = bindings(httpx.get(server + "/sparql", params={"query": q}))
        theirs = bindings(httpx.get(oxigraph_server + "/query", params={"query": q},
                                    headers={"accept": "application/sparql-results+json"}))
        assert ours == theirs and ours


@pytest.mark.e2e
@pytest.mark.slow
def test_consistency_endpoint_names_individuals(server):
    r = httpx.post(server + "/update", headers=WRITE, data={"update": SPARQL_PREFIXES +
                   "INSERT DATA { GRAPH <https://example.org/manual> { data:b9 a sss:ResidentialBuilding ; "
                   "sss:DC data:building-1 ; sss:EC data:building-1 } }"})
    assert r.status_code == 204
    report = httpx.post(server + "/ontology/check", timeout=300).json()
    assert report["consistent"] is False
    assert {"https://w3id.org/sss/data/b9", "https://w3id.org/sss/data/building-1"} <= set(report["individuals"])
    httpx.post(server + "/update", headers=WRITE, data={"update": "DROP GRAPH <https://example.org/manual>"})
    assert httpx.post(server + "/ontology/check", timeout=300).json()["consistent"] is True


@pytest.mark.e2e
def test_rcc8_consistency_endpoint_names_the_conflicting_facts(server):
    conflict = (SPARQL_PREFIXES + "INSERT DATA { GRAPH <https://example.org/manual> { "
                "data:area-a a sss:SpatialConcept . "
                "data:building-2 sss:DC data:area-a . data:victim-1 sss:TPP data:area-a } }")
    assert httpx.post(server + "/update", headers=WRITE, data={"update": conflict}).status_code == 204
    doc = httpx.get(server + "/consistency", params={"hermit": "false"}, timeout=120).json()
    assert doc["ok"] is False and doc["hermit"]["consistent"] is None
    (c,) = doc["rcc8"]["conflicts"]
    assert set(c["individuals"]) == {"https://w3id.org/sss/data/" + x for x in ("victim-1", "building-2", "area-a")}
    assert {g["graph"] for f in c["facts"] for g in f["sources"]} >= {"https://example.org/manual"}
    assert httpx.get(server + "/consistency", params={"max_conflicts": 0}).status_code == 400
    httpx.post(server + "/update", headers=WRITE, data={"update": "DROP GRAPH <https://example.org/manual>"})
    assert httpx.get(server + "/consistency", params={"hermit": "false"}, timeout=120).json()["ok"] is True


@pytest.fixture(scope="module")
def client():
    """The app in this process, over an in-memory knowledge base."""
    from fastapi.testclient import TestClient

    from sss_kb.api import create_app

    return TestClient(create_app(max_query_chars=100, token=TOKEN), headers=WRITE)


def test_every_error_answers_json_with_a_message(client):
    cases = [
        (client.get("/sparql", params={"query": "SELECT ?x WHERE { ?x"}), 400, "SPARQL syntax error"),
        (client.post("/update", data={"update": "INSERT DATA {"}), 400, "SPARQL Update syntax error"),
        (client.get("/sparql", params={"query": ""}), 400, "missing 'query' parameter"),
        (client.get("/sparql", params={"query": "ASK {}" + " " * 100}), 413, "exceeds the limit of 100"),
        (client.post("/graphs", content=b"x", headers={"content-type": "text/plain"}), 415, "name the RDF format"),
        (client.get("/consistency", params={"max_conflicts": "many"}), 422, "max_conflicts"),
        (client.post("/graphs", params={"replace": "perhaps"}, content=b"x"), 422, "replace"),
        (client.get("/nowhere"), 404, "Not Found"),
        (client.delete("/health"), 405, "Method Not Allowed"),
    ]
    for r, status, message in cases:
        assert r.status_code == status and message in r.json()["error"], (status, r.text)
        assert set(r.json()) == {"error"} and r.headers["content-type"] == "application/json"


def test_openapi_names_every_status_and_media_type(client):
    spec = client.get("/openapi.json").json()
    assert "HTTPValidationError" not in spec["components"]["schemas"]
    paths = spec["paths"]
    get, post = paths["/sparql"]["get"], paths["/sparql"]["post"]
    assert {"200", "400", "413"} <= set(get["responses"]) and "415" in post["responses"]
    assert {"application/sparql-results+json", "text/csv", "text/turtle", "application/ld+json"} \
        <= set(get["responses"]["200"]["content"])
    assert set(post["requestBody"]["content"]) == {"application/sparql-query", "application/x-www-form-urlencoded"}
    assert set(paths["/export"]["get"]["responses"]["200"]["content"]) == {
        "text/turtle", "application/rdf+xml", "application/ld+json", "application/n-triples", "application/n-quads",
        "application/trig"}
    assert paths["/update"]["post"]["responses"].keys() >= {"204", "400", "413", "415"}
    ids = [op["operationId"] for operations in paths.values() for op in operations.values()]
    assert len(ids) == len(set(ids)), "a generated client needs one name per operation"
    for path, operations in paths.items():
        for method, op in operations.items():
            for status, response in op["responses"].items():
                if status.startswith("4"):
                    ref = response["content"]["application/json"]["schema"]["$ref"]
                    assert ref.endswith("/Problem"), (method, path, status)

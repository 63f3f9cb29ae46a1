"""The SPARQL 1.1 Protocol, to the letter: the W3C test manifest against a real `sss serve`, and the
points of the Recommendation the manifest leaves out (q-values, 406, FROM, the union in updates)."""

import os

import httpx
import pytest
from conftest import ROOT, WRITE, serve_oxigraph, serve_sss, stop_server
from w3c_protocol import Step, check, is_update, read_manifest, run_test

W3C = ROOT.parent / "shared" / "w3c-sparql-tests"
MANIFEST = W3C / "protocol" / "manifest.ttl"
GSP_MANIFEST = W3C / "graph-store-protocol" / "manifest.ttl"
_missing = not MANIFEST.is_file()
TESTS = {} if _missing else {t.name: t for t in read_manifest(MANIFEST)}
GSP_TESTS = {} if _missing else {t.name: t for t in read_manifest(GSP_MANIFEST)}
needs_w3c = pytest.mark.skipif(_missing and not os.environ.get("CI"),
                               reason="../shared/w3c-sparql-tests is not here (and this is not CI)")

JSON = "application/sparql-results+json"
XML = "application/sparql-results+xml"


@pytest.fixture(scope="module", params=["embedded", "remote"])
def server(request, tmp_path_factory):
    """`sss serve` on each back end: its own store on disk, and a real `oxigraph serve` it reaches by HTTP."""
    if request.param == "embedded":
        base, proc = serve_sss(tmp_path_factory.mktemp("kb"))
        yield base
        stop_server(proc)
        return
    store, oxigraph = serve_oxigraph(tmp_path_factory.mktemp("oxigraph"))
    base, proc = serve_sss(None, store=store)
    yield base
    stop_server(proc)
    stop_server(oxigraph)


def update(base, text, **params):
    r = httpx.post(base + "/update", params=params, content=text.encode(),
                   headers={"content-type": "application/sparql-update", **WRITE})
    return r


def ask(base, text, **params):
    r = httpx.get(base + "/sparql", params={"query": text, **params}, headers={"accept": JSON})
    assert r.status_code == 200, r.text
    return r.json()["boolean"]


@needs_w3c
def test_the_manifests_hold_all_their_tests_in_order():
    assert len(TESTS) == 34
    assert list(TESTS)[0] == "query_post_form" and list(TESTS)[-1] == "bad_update_dataset_conflict"
    assert sum(is_update(t, s) for t in TESTS.values() for s in t.steps) == 14
    assert len(GSP_TESTS) == 13 and list(GSP_TESTS)[0] == "put_get_repeat_direct"


@needs_w3c
def test_the_manifests_read_through_a_symlink(tmp_path):
    """CI links ../shared into place: the manifests' own IRIs and data files resolve through the link."""
    (tmp_path / "shared").symlink_to(W3C.parent)
    linked = read_manifest(tmp_path / "shared" / W3C.name / "protocol" / "manifest.ttl")
    assert [t.name for t in linked] == list(TESTS)
    assert all(p.is_file() for t in linked for p in t.graphs.values())
    assert len(read_manifest(tmp_path / "shared" / W3C.name / "graph-store-protocol" / "manifest.ttl")) == 13


@needs_w3c
@pytest.mark.e2e
@pytest.mark.parametrize("name", list(TESTS) or ["manifest missing"])
def test_w3c_protocol(server, name):
    problems = run_test(server, TESTS[name], headers=WRITE)
    assert not problems, f"{TESTS[name].label}: " + "; ".join(problems)


@needs_w3c
@pytest.mark.e2e
@pytest.mark.parametrize("name", list(GSP_TESTS) or ["manifest missing"])
def test_w3c_graph_store_protocol(server, name):
    problems = run_test(server, GSP_TESTS[name], headers=WRITE)
    assert not problems, f"{GSP_TESTS[name].label}: " + "; ".join(problems)


def test_the_runner_refuses_wrong_answers():
    """The checks the conformance test rests on fail on a wrong answer, not only pass on a right one."""
    step = Step("GET", "/sparql/?query=ASK%20%7B%7D", {}, None, {"2xx", "3xx"}, "boolean", True)

    def resp(status, media, body):
        return httpx.Response(status, headers={"content-type": media}, content=body)

    assert check(step, resp(200, JSON, b'{"head": {}, "boolean": true}')) == []
    assert check(step, resp(200, JSON, b'{"head": {}, "boolean": false}')) == ["boolean False, expected True"]
    assert check(step, resp(200, "text/csv", b"true"))[0].startswith("content type 'text/csv'")
    assert check(step, resp(500, JSON, b"{}"))[0].startswith("status 500")
    xml = b'<sparql xmlns="http://www.w3.org/2005/sparql-results#"><head/><boolean>true</boolean></sparql>'
    assert check(step, resp(200, XML, xml)) == []
    table = Step("POST", "/sparql/", {}, b"SELECT", {"2xx"}, "tabular")
    assert check(table, resp(200, JSON, b'{"head": {"vars": []}}')) != []


@pytest.mark.e2e
def test_accept_weighs_q_values_and_answers_406_when_nothing_fits(server):
    q = {"query": "SELECT (1 AS ?one) {}"}
    r = httpx.get(server + "/sparql", params=q, headers={"accept": f"{XML};q=0.1, {JSON}"})
    assert r.headers["content-type"].startswith(JSON)
    r = httpx.get(server + "/sparql", params=q, headers={"accept": "text/*;q=0.2, application/*;q=0.1"})
    assert r.headers["content-type"].startswith("text/csv") and r.text.splitlines() == ["one", "1"]
    r = httpx.get(server + "/sparql", params=q, headers={"accept": "text/html"})
    assert r.status_code == 406 and "application/sparql-results+json" in r.json()["error"]
    ask_csv = httpx.get(server + "/sparql", params={"query": "ASK {}"}, headers={"accept": "text/csv"})
    assert ask_csv.status_code == 406
    graph = httpx.get(server + "/sparql", params={"query": "CONSTRUCT { <urn:s> <urn:p> 1 } {}"},
                      headers={"accept": "application/n-triples;q=0.5, text/turtle;q=0.4"})
    assert graph.headers["content-type"].startswith("application/n-triples")


@pytest.mark.e2e
def test_the_dataset_comes_from_the_query_or_the_protocol_and_updates_see_the_union(server):
    assert update(server, "DROP ALL ; INSERT DATA { GRAPH <urn:a> { <urn:x> <urn:p> 1 } "
                          "GRAPH <urn:b> { <urn:y> <urn:p> 2 } }").status_code == 204
    # the default graph is the union; FROM names the query's own; the protocol's replaces both
    assert ask(server, "ASK { <urn:x> <urn:p> 1 . <urn:y> <urn:p> 2 }")
    assert not ask(server, "ASK FROM <urn:a> { <urn:y> ?p ?o }")
    assert ask(server, "ASK FROM <urn:a> { <urn:y> ?p ?o }", **{"default-graph-uri": "urn:b"})
    # an update's WHERE matches what a query sees, and its own USING is kept
    assert update(server, "INSERT { GRAPH <urn:c> { ?s <urn:seen> true } } WHERE { ?s <urn:p> ?o }").status_code == 204
    assert ask(server, "ASK { GRAPH <urn:c> { <urn:x> <urn:seen> true . <urn:y> <urn:seen> true } }")
    assert update(server, "INSERT { GRAPH <urn:d> { ?s <urn:seen> true } } USING <urn:b> "
                          "WHERE { ?s <urn:p> ?o }").status_code == 204
    assert not ask(server, "ASK { GRAPH <urn:d> { <urn:x> ?p ?o } }")
    # a triple written to the default graph by one operation is matched by the next one's WHERE
    assert update(server, "INSERT DATA { <urn:z> <urn:p> 3 } ; "
                          "INSERT { GRAPH <urn:e> { ?s <urn:seen> true } } WHERE { ?s <urn:p> 3 }").status_code == 204
    assert ask(server, "ASK { GRAPH <urn:e> { <urn:z> <urn:seen> true } }")
    # DELETE WHERE over the union, with the protocol's dataset
    assert update(server, "DELETE WHERE { GRAPH <urn:c> { ?s <urn:seen> ?v } }",
                  **{"using-named-graph-uri": "urn:c"}).status_code == 204
    assert not ask(server, "ASK { GRAPH <urn:c> { ?s ?p ?o } }")
    # nothing of the copy that let the WHERE read the default graph is left
    names = httpx.get(server + "/sparql", params={"query": "SELECT DISTINCT ?g { GRAPH ?g {} }"},
                      headers={"accept": JSON}).json()["results"]["bindings"]
    assert {b["g"]["value"] for b in names} == {f"urn:{g}" for g in "abcde"}


@pytest.mark.e2e
def test_requests_the_protocol_refuses(server):
    assert update(server, "WITH <urn:a> DELETE { ?s ?p ?o } WHERE { ?s ?p ?o }",
                  **{"using-graph-uri": "urn:b"}).status_code == 400
    r = httpx.get(server + "/sparql", params=[("query", "ASK {}"), ("query", "ASK {}")])
    assert r.status_code == 400 and "2 'query' parameters" in r.json()["error"]
    r = httpx.post(server + "/sparql", content="ASK {}".encode("utf-16"),
                   headers={"content-type": "application/sparql-query"})
    assert r.status_code == 400 and "not UTF-8" in r.json()["error"]
    r = httpx.post(server + "/sparql", content=b"ASK {}", headers={"content-type": "application/sparql-query; "
                                                                                    "charset=latin1"})
    assert r.status_code == 415 and "latin1" in r.json()["error"]
    r = httpx.get(server + "/sparql", params={"query": "ASK {}", "default-graph-uri": "not an iri"})
    assert r.status_code == 400 and "default-graph-uri" in r.json()["error"]
    assert httpx.put(server + "/sparql", params={"query": "ASK {}"}).status_code == 405
    assert httpx.get(server + "/update", params={"update": "CLEAR ALL"}).status_code == 405


@pytest.mark.e2e
def test_service_description_and_base_iri(server):
    import rdflib

    r = httpx.get(server + "/sparql", headers={"accept": "text/turtle"})
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/turtle")
    g = rdflib.Graph().parse(data=r.text, format="turtle")
    sd = rdflib.Namespace("http://www.w3.org/ns/sparql-service-description#")
    service = next(g.subjects(rdflib.RDF.type, sd.Service))
    assert str(g.value(service, sd.endpoint)) == server + "/sparql"
    assert set(g.objects(service, sd.supportedLanguage)) == {sd.SPARQL11Query, sd.SPARQL11Update}
    assert update(server, "INSERT DATA { GRAPH <urn:base> { <urn:s> <urn:p> <relative> } }").status_code == 204
    assert ask(server, f"ASK {{ GRAPH <urn:base> {{ <urn:s> <urn:p> <{server}/relative> }} }}")


@pytest.mark.e2e
def test_graph_store_writes_are_whole_guarded_and_named(server):
    turtle = {"content-type": "text/turtle", **WRITE}
    g = {"graph": "urn:sss:test:gsp"}
    assert update(server, "DROP ALL").status_code == 204
    assert httpx.put(server + "/store", params=g, content=b"<urn:s> <urn:p> 1 .", headers=turtle).status_code == 201
    # a document that does not parse changes nothing, and says where it broke
    r = httpx.put(server + "/store", params=g, content=b"<urn:s> <urn:p> 2 .\n<urn:s> <urn:p> .", headers=turtle)
    assert r.status_code == 400 and r.json()["error"].startswith("request body:2: syntax error")
    r = httpx.get(server + "/store", params=g, headers={"accept": "application/n-triples"})
    one = '<urn:s> <urn:p> "1"^^<http://www.w3.org/2001/XMLSchema#integer> .'
    assert r.status_code == 200 and r.text.strip() == one
    # writes need the token; reads of a graph SSS keeps are open, its writes refused
    r = httpx.put(server + "/store", params=g, content=b"<urn:s> <urn:p> 3 .", headers={"content-type": "text/turtle"})
    assert r.status_code == 401
    site = {"graph": "https://w3id.org/sss/graph/site"}
    r = httpx.put(server + "/store", params=site, content=b"<urn:s> <urn:p> 3 .", headers=turtle)
    assert r.status_code == 400 and "keeps itself" in r.json()["error"]
    assert httpx.delete(server + "/store", params={"graph": "https://w3id.org/sss/graph/inferred"},
                        headers=WRITE).status_code == 400
    # the protocol's refusals
    assert httpx.put(server + "/store", params=g, content=b"x", headers=WRITE).status_code == 415
    assert httpx.put(server + "/store", params=g, content=b"x", headers={"content-type": "application/trig",
                                                                        **WRITE}).status_code == 415
    assert httpx.get(server + "/store", params={**g, "default": ""}).status_code == 400
    assert httpx.get(server + "/store").status_code == 400
    assert httpx.get(server + "/store", params=g, headers={"accept": "text/html"}).status_code == 406
    head = httpx.head(server + "/store", params=g)
    assert head.status_code == 200 and head.content == b"" and head.headers["content-type"].startswith("text/turtle")
    # POST adds; DELETE drops, then 404
    assert httpx.post(server + "/store", params=g, content=b"<urn:s> <urn:q> 2 .", headers=turtle).status_code == 204
    assert ask(server, "ASK { GRAPH <urn:sss:test:gsp> { <urn:s> <urn:p> 1 ; <urn:q> 2 } }")
    assert httpx.delete(server + "/store", params=g, headers=WRITE).status_code == 204
    assert httpx.get(server + "/store", params=g).status_code == 404
    assert httpx.delete(server + "/store", params=g, headers=WRITE).status_code == 404

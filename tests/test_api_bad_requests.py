"""Bad requests to a real `sss serve` holding a scene: each gets its status and a message, the server keeps
answering, and the knowledge base is exactly as it was (its N-Quads export, byte for byte)."""

import httpx
import pytest
from conftest import WRITE, run_sss, serve_sss, stop_server

SERVICE = "SELECT * WHERE { SERVICE <http://10.255.255.1/sparql> { ?s ?p ?o } }"


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    data = tmp_path_factory.mktemp("kb")
    run_sss("demo", "--example", "--no-check", data=data, check=True)
    base, proc = serve_sss(data, "--max-body-mb", 1, "--query-timeout", 2, "--max-rows", 20000)
    yield base
    stop_server(proc)


def snapshot(base) -> bytes:
    r = httpx.get(base + "/export", params={"format": "nq"}, timeout=60)
    assert r.status_code == 200
    return b"\n".join(sorted(r.content.splitlines()))


def form(field, text):
    return {"content": f"{field}={httpx.QueryParams({field: text})[field]}".encode(),
            "headers": {"content-type": "application/x-www-form-urlencoded", **WRITE}}


BAD = [
    # (method, path, request keywords, status, words in the message)
    ("GET", "/sparql", {"params": {"query": "SELECT * WHERE { ?s ?p"}}, 400, "SPARQL syntax error"),
    ("POST", "/sparql", {"content": ("SELECT * { ?s ?p ?o } #" + "x" * 1_100_000).encode(),
                         "headers": {"content-type": "application/sparql-query"}}, 413, "limit"),
    ("GET", "/sparql", {"params": {"query": "SELECT * { ?a ?b ?c . ?d ?e ?f }"}}, 413, "more than 20000 rows"),
    ("GET", "/sparql", {"params": {"query": SERVICE}}, 400, "SERVICE is refused"),
    ("POST", "/sparql", {"content": b"ASK {}", "headers": {"content-type": "text/plain"}}, 415, "application/sparql"),
    ("POST", "/update", {"content": b"DROP ALL", "headers": {"content-type": "application/sparql-update"}}, 401,
     "Bearer"),
    ("POST", "/update", {"content": b"DROP ALL", "headers": {"content-type": "application/sparql-update",
                                                            "authorization": "Bearer nope"}}, 403, "token"),
    ("POST", "/update", form("update", "LOAD <http://10.255.255.1/x.ttl>"), 400, "LOAD is refused"),
    ("POST", "/update", form("update", "INSERT DATA { <urn:s> <urn:p> }"), 400, "SPARQL Update syntax error"),
    ("POST", "/update", {"content": b"x" * (2 * 1024 * 1024), "headers": {"content-type": "application/sparql-update",
                                                                          **WRITE}}, 413, "limit"),
    ("PUT", "/store", {"params": {"graph": "urn:sss:test"}, "content": b"<urn:s> <urn:p> .",
                       "headers": {"content-type": "text/turtle", **WRITE}}, 400, "syntax error"),
    ("PUT", "/store", {"params": {"graph": "https://w3id.org/sss/graph/ontology"}, "content": b"<urn:s> <urn:p> 1 .",
                       "headers": {"content-type": "text/turtle", **WRITE}}, 400, "keeps itself"),
    ("DELETE", "/store/../graph/ontology", {"headers": WRITE}, 404, ""),
    ("GET", "/store", {"params": {"graph": "../../etc/passwd"}}, 400, "not an absolute IRI"),
    ("GET", "/objects/..%2F..%2Fetc%2Fpasswd", {}, 400, "not an object id"),
    ("GET", "/objects/building-2/../../../etc/passwd", {}, 404, ""),
    ("POST", "/graphs", {"content": b'<urn:s> <urn:p> "1" .\n<urn:t> <urn:p> .', "headers": {
        "content-type": "application/n-triples", **WRITE}}, 400, "request body:2"),
    ("POST", "/graphs", {"params": {"scanner": "\x14scanner 1"}, "content": b"<urn:s> <urn:p> <urn:o> .",
                         "headers": {"content-type": "application/n-triples", **WRITE}}, 400,
     "the scanner must be an absolute IRI"),
    ("POST", "/ingest", {"params": {"format": "docx"}, "content": b"x", "headers": WRITE}, 400, "unknown format"),
]


@pytest.mark.e2e
def test_bad_requests_change_nothing_and_the_server_goes_on(server):
    before = snapshot(server)
    for method, path, kwargs, status, words in BAD:
        r = httpx.request(method, server + path, timeout=60, **kwargs)
        assert r.status_code == status, (method, path, r.status_code, r.text[:300])
        if words:
            assert words in r.json()["error"], (method, path, r.text[:300])
        assert "Traceback" not in r.text
        assert httpx.get(server + "/health", timeout=5).status_code == 200
    assert snapshot(server) == before
    # and the knowledge base still answers the command post
    r = httpx.get(server + "/sparql", params={"query": "ASK { ?b a/<http://www.w3.org/2000/01/rdf-schema#subClassOf>* "
                                                           "<https://w3id.org/sss/ontology#Building> }"},
                  headers={"accept": "application/sparql-results+json"})
    assert r.json()["boolean"] is True

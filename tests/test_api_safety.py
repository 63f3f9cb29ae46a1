"""A server that is safe by default: writes behind a token, reads behind one when set, no URL fetched
for a request, no traceback in an answer, CORS only for the origins named."""

import socket
import threading

import httpx
import pytest
from conftest import serve_sss, stop_server

WRITE_TOKEN, READ_TOKEN = "write-secret", "read-secret"
ASK = {"query": "ASK { ?s ?p ?o }"}
INSERT = "INSERT DATA { GRAPH <urn:g> { <urn:s> <urn:p> 1 } }"


def bearer(token):
    return {"authorization": f"Bearer {token}"}


def serve(tmp_path, env, *args):
    return serve_sss(tmp_path, *args, env=env)


def quads(base, headers=None):
    return httpx.get(base + "/health", params={"quads": "true"}, headers=headers or {}).json()["quads"]


@pytest.mark.e2e
def test_a_server_without_a_token_is_read_only(tmp_path):
    base, proc = serve(tmp_path, {"SSS_TOKEN": ""})
    try:
        before = quads(base)
        assert httpx.get(base + "/sparql", params=ASK).status_code == 200
        writes = [httpx.post(base + "/update", data={"update": INSERT}),
                  httpx.post(base + "/graphs", content=b"<urn:s> <urn:p> 1 .",
                             headers={"content-type": "application/n-triples"}),
                  httpx.post(base + "/rules/run")]
        for r in writes:
            assert r.status_code == 403 and "read-only" in r.json()["error"], r.text
        assert quads(base) == before
    finally:
        stop_server(proc)


@pytest.mark.e2e
def test_writes_need_the_write_token_and_reads_the_read_token(tmp_path):
    base, proc = serve(tmp_path, {"SSS_TOKEN": WRITE_TOKEN, "SSS_READ_TOKEN": READ_TOKEN})
    try:
        assert httpx.get(base + "/health").status_code == 200   # open for monitors
        before = quads(base)
        r = httpx.get(base + "/sparql", params=ASK)
        assert r.status_code == 401 and r.headers["www-authenticate"].startswith("Bearer")
        assert httpx.get(base + "/sparql", params=ASK, headers=bearer("guess")).status_code == 403
        assert httpx.get(base + "/graphs", headers=bearer(READ_TOKEN)).status_code == 200
        assert httpx.get(base + "/sparql", params=ASK, headers=bearer(WRITE_TOKEN)).status_code == 200
        for headers, status in (({}, 401), (bearer("guess"), 403), (bearer(READ_TOKEN), 403)):
            r = httpx.post(base + "/update", data={"update": INSERT}, headers=headers)
            assert r.status_code == status, (headers, r.text)
            assert quads(base) == before
        assert httpx.post(base + "/update", data={"update": INSERT}, headers=bearer(WRITE_TOKEN)).status_code == 204
        assert quads(base) == before + 1
    finally:
        stop_server(proc)


class Listener:
    """A TCP port that records whether anything connected to it."""

    def __init__(self):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(4)
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.connected = False
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._accept, daemon=True)
        self.thread.start()

    def _accept(self):
        while not self.stop.is_set():
            try:
                conn, _ = self.sock.accept()
            except OSError:
                continue
            self.connected = True
            conn.close()

    def close(self):
        self.stop.set()
        self.thread.join()
        self.sock.close()


@pytest.mark.e2e
def test_service_and_load_are_refused_and_nothing_is_fetched(tmp_path):
    base, proc = serve(tmp_path, {"SSS_TOKEN": WRITE_TOKEN})
    listener = Listener()
    try:
        url = f"http://127.0.0.1:{listener.port}/x"
        for query in (f"SELECT * WHERE {{ SERVICE <{url}> {{ ?s ?p ?o }} }}",
                      f"select * {{ ?a ?b ?c OPTIONAL {{ service silent <{url}> {{ ?s ?p ?o }} }} }}"):
            r = httpx.get(base + "/sparql", params={"query": query})
            assert r.status_code == 400 and "SERVICE is refused" in r.json()["error"], r.text
        for update in (f"LOAD <{url}>", f"LOAD SILENT <{url}> INTO GRAPH <urn:g>",
                       f"INSERT {{ ?s ?p ?o }} WHERE {{ SERVICE <{url}> {{ ?s ?p ?o }} }}"):
            r = httpx.post(base + "/update", data={"update": update}, headers=bearer(WRITE_TOKEN))
            assert r.status_code == 400 and "is refused" in r.json()["error"], r.text
        # a word inside a string or an IRI is not the keyword
        r = httpx.get(base + "/sparql", params={"query": 'ASK { ?s ?p "SERVICE <x>" }'})
        assert r.status_code == 200
        assert not listener.connected
    finally:
        listener.close()
        stop_server(proc)


def test_a_bug_answers_500_without_its_traceback(monkeypatch):
    from fastapi.testclient import TestClient

    from sss_kb.api import create_app

    app = create_app()

    def broken(*args, **kwargs):
        raise ZeroDivisionError("secret detail")

    monkeypatch.setattr(app.state.kb, "query", broken)
    r = TestClient(app, raise_server_exceptions=False).get("/sparql", params={"query": "ASK {}"})
    assert r.status_code == 500
    assert r.json() == {"error": "internal server error; the server's log has the details"}
    assert "secret detail" not in r.text and "Traceback" not in r.text


def test_cors_answers_only_the_origins_named():
    from fastapi.testclient import TestClient

    from sss_kb.api import create_app

    preflight = {"origin": "http://command-post.local", "access-control-request-method": "POST",
                 "access-control-request-headers": "authorization, content-type"}
    open_to = TestClient(create_app(cors_origins=("http://command-post.local",)))
    r = open_to.options("/sparql", headers=preflight)
    assert r.status_code == 200 and r.headers["access-control-allow-origin"] == "http://command-post.local"
    r = TestClient(create_app()).options("/sparql", headers=preflight)
    assert "access-control-allow-origin" not in r.headers


@pytest.mark.e2e
def test_the_docs_page_loads_nothing_from_another_host(tmp_path):
    """/docs and /redoc name only scripts and styles the server itself serves (the field has no CDN)."""
    import re

    base, proc = serve(tmp_path, {})
    try:
        for page in ("/docs", "/redoc"):
            html = httpx.get(base + page).text
            assets = re.findall(r'(?:src|href)="([^"]+)"', html)
            scripts = [a for a in assets if a.endswith((".js", ".css", ".png"))]
            assert scripts, html
            assert not [a for a in assets if a.startswith(("http:", "https:", "//"))], assets
            for asset in scripts:
                r = httpx.get(base + asset)
                assert r.status_code == 200 and len(r.content) > 1000, asset
        assert httpx.get(base + "/openapi.json").json()["info"]["title"] == "SSS knowledge base"
    finally:
        stop_server(proc)


@pytest.mark.e2e
def test_a_runaway_query_is_stopped_by_time_and_by_rows(tmp_path):
    import time

    base, proc = serve(tmp_path, {"SSS_TOKEN": WRITE_TOKEN}, "--query-timeout", "1", "--max-rows", "5000")
    try:
        data = " ".join(f"<urn:s{i}> <urn:p> {i} ." for i in range(300))
        assert httpx.post(base + "/update", data={"update": f"INSERT DATA {{ {data} }}"},
                          headers=bearer(WRITE_TOKEN)).status_code == 204
        # millions of rows, read as Oxigraph makes them: over the row limit long before the end
        r = httpx.get(base + "/sparql", params={"query": "SELECT * { ?a ?b ?c . ?d ?e ?f }"}, timeout=60)
        assert r.status_code == 413 and "more than 5000 rows" in r.json()["error"]
        # 27 million joins that find no row: tens of seconds on any machine, answered at the
        # time limit, and the server goes on
        slow = ('SELECT ?a { ?a <urn:p> ?c . ?d <urn:p> ?f . ?g <urn:p> ?h '
                'FILTER (CONCAT(STR(?c), STR(?f), STR(?h)) = "none") }')
        started = time.monotonic()
        r = httpx.get(base + "/sparql", params={"query": slow}, timeout=60)
        took = time.monotonic() - started
        assert r.status_code == 503 and "longer than 1 s" in r.json()["error"], r.text
        assert took < 5, took
        assert httpx.get(base + "/health", timeout=5).status_code == 200
        small = httpx.get(base + "/sparql", params={"query": "SELECT ?s { ?s <urn:p> 7 }"},
                          headers={"accept": "text/tab-separated-values"}, timeout=30)
        assert small.status_code == 200 and small.text.splitlines() == ["?s", "<urn:s7>"]
    finally:
        stop_server(proc)

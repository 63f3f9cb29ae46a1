"""The knowledge base in a remote store: `sss --store URL` against a real `oxigraph serve` on 127.0.0.1.

The knowledge-base, ingest, rules and protocol tests run on both back ends (the ``new_kb`` and ``kb``
fixtures, and the servers of the protocol and job tests). These are the points only a remote store has:
what SSS writes is in the store itself, several SSS processes share it, it outlives them, and a store
that does not answer is named as such.
"""

import httpx
import pytest
from conftest import BIN, WRITE, run_sss, serve_oxigraph, serve_sss, start_server, stop_server

from extractors.model import SemanticModel, SemanticObject
from sss_kb.store import KnowledgeBase, StoreUnavailable
from sss_kb.vocab import INFERRED_GRAPH, ONTOLOGY_GRAPH

SELECT_JSON = {"accept": "application/sparql-results+json"}


def oxigraph_select(store: str, query: str) -> list[dict]:
    """Rows straight from the Oxigraph server, not through SSS."""
    r = httpx.post(store + "/query", data={"query": query}, headers=SELECT_JSON, timeout=30)
    r.raise_for_status()
    return [{k: v["value"] for k, v in b.items()} for b in r.json()["results"]["bindings"]]


def graphs_in(store: str) -> set[str]:
    return {r["g"] for r in oxigraph_select(store, "SELECT ?g { GRAPH ?g { } }")}


@pytest.fixture
def store(tmp_path):
    base, proc = serve_oxigraph(tmp_path / "oxigraph")
    yield base
    stop_server(proc)


def hut_model(tmp_path, name="hut.las"):
    hut = SemanticObject(id=0, area_class="building", bbox_min=[0, 0, 0], bbox_max=[6, 4, 3], points=800,
                         centroid=[3, 2, 1.5])
    path = tmp_path / f"{name}.json"
    SemanticModel(source=name, objects=[hut]).to_json(path)
    return path


@pytest.mark.e2e
def test_the_cli_keeps_the_knowledge_base_in_the_store(store, tmp_path):
    run_sss("--store", store, "ingest", hut_model(tmp_path), "--time", "2026-05-04T09:30:00Z", check=True)
    got = graphs_in(store)
    assert ONTOLOGY_GRAPH in got and any(g.startswith("https://w3id.org/sss/graph/ingest/") for g in got)
    assert not (tmp_path / "sss-data").exists()
    buildings = oxigraph_select(store, "SELECT ?b { GRAPH ?g { ?b a <https://w3id.org/sss/ontology#Building> } }")
    assert len(buildings) == 1
    out = run_sss("--store", store, "query", "--format", "csv",
                  "SELECT ?b WHERE { ?b a <https://w3id.org/sss/ontology#Building> }", check=True).stdout
    assert out.splitlines() == ["b", buildings[0]["b"]]
    run_sss("--store", store, "rules", "run", check=True)
    assert INFERRED_GRAPH in graphs_in(store)
    listed = run_sss("--store", store, "kb", "graphs", check=True).stdout
    assert [g for g in got if g.startswith("https://w3id.org/sss/graph/ingest/")][0] in listed


@pytest.mark.e2e
def test_a_store_whose_endpoints_are_named_one_by_one(store, tmp_path):
    """`--store-query`, `--store-update`, `--store-data` and `--store-union graphs`, as for Fuseki or GraphDB:
    the base URL here leads nowhere, so every request must go to the endpoints named."""
    from conftest import free_port

    nowhere = f"http://127.0.0.1:{free_port()}"
    named = ["--store", nowhere, "--store-query", store + "/query", "--store-update", store + "/update",
             "--store-data", store + "/store", "--store-union", "graphs"]
    run_sss(*named, "ingest", hut_model(tmp_path), "--time", "2026-05-04T09:30:00Z", check=True)
    run_sss(*named, "rules", "run", check=True)
    assert {ONTOLOGY_GRAPH, INFERRED_GRAPH} <= graphs_in(store)
    out = run_sss(*named, "query", "--format", "csv",
                  "SELECT ?b WHERE { ?b a <https://w3id.org/sss/ontology#Building> }", check=True).stdout
    assert len(out.splitlines()) == 2
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    proc = start_server([str(BIN / "sss"), *named, "serve", "--port", str(port), "--log-level", "warning"],
                        base + "/health")
    try:
        r = httpx.get(base + "/sparql", params={"query": "SELECT ?b WHERE { ?b a "
                                                          "<https://w3id.org/sss/ontology#Building> }"})
        assert r.status_code == 200 and len(r.json()["results"]["bindings"]) == 1
    finally:
        stop_server(proc)
    r = run_sss("--store-query", store + "/query", "query", "ASK {}", data=tmp_path / "kb")
    assert r.returncode == 1 and "query_endpoint given without a remote store" in r.stderr


@pytest.mark.e2e
def test_two_servers_share_one_store_that_outlives_them(store, tmp_path):
    a, proc_a = serve_sss(None, store=store)
    b, proc_b = serve_sss(None, store=store)
    try:
        turtle = b"<urn:sss:test:b1> <https://w3id.org/sss/ontology#isChecked> true ."
        r = httpx.put(a + "/store", params={"graph": "urn:sss:test:notes"}, content=turtle,
                      headers={"content-type": "text/turtle", **WRITE})
        assert r.status_code == 201, r.text
        r = httpx.get(b + "/sparql", params={"query": "SELECT ?c { <urn:sss:test:b1> ?p ?c }"}, headers=SELECT_JSON)
        assert r.json()["results"]["bindings"][0]["c"]["value"] == "true"
        ground = b"<urn:sss:test:road> a <https://w3id.org/sss/ontology#Ground> ."
        assert httpx.post(b + "/store", params={"graph": "urn:sss:test:map"}, content=ground,
                          headers={"content-type": "text/turtle", **WRITE}).status_code == 201
        r = httpx.post(a + "/rules/run", headers=WRITE, timeout=60)   # reads what b wrote
        assert r.status_code == 200 and r.json()["facts"] >= 1, r.text
    finally:
        stop_server(proc_a)
        stop_server(proc_b)
    assert {"urn:sss:test:notes", INFERRED_GRAPH, ONTOLOGY_GRAPH} <= graphs_in(store)
    c, proc_c = serve_sss(None, store=store)
    try:   # a new server on the same store: everything is still there
        r = httpx.get(c + "/store", params={"graph": "urn:sss:test:notes"}, headers={"accept": "application/n-triples"})
        assert r.status_code == 200
        assert r.text.strip() == ('<urn:sss:test:b1> <https://w3id.org/sss/ontology#isChecked> '
                                  '"true"^^<http://www.w3.org/2001/XMLSchema#boolean> .')
    finally:
        stop_server(proc_c)


@pytest.mark.e2e
def test_an_ingest_that_fails_leaves_the_store_as_it_was(store, tmp_path):
    kb = KnowledgeBase(store=store)
    kb.ensure_ontology()
    before = len(kb)
    bad = tmp_path / "broken.json"
    bad.write_text(hut_model(tmp_path).read_text()[:-40])
    r = run_sss("--store", store, "ingest", bad, "--time", "2026-05-04T09:30:00Z")
    assert r.returncode == 1 and "sss: error:" in r.stderr
    assert len(kb) == before and graphs_in(store) == {ONTOLOGY_GRAPH}


@pytest.mark.e2e
def test_a_store_that_does_not_answer_is_named(tmp_path):
    from conftest import free_port

    gone = f"http://127.0.0.1:{free_port()}"
    r = run_sss("--store", gone, "query", "ASK {}")
    assert r.returncode == 1 and f"cannot reach the store at {gone}" in r.stderr and "Traceback" not in r.stderr
    with pytest.raises(StoreUnavailable, match="cannot reach"):
        KnowledgeBase(store=gone)
    store, oxigraph = serve_oxigraph()
    base, proc = serve_sss(None, store=store)
    try:
        assert httpx.get(base + "/health").json()["store"] == store
        stop_server(oxigraph)   # the store goes away under a running server: 502, naming it
        r = httpx.get(base + "/sparql", params={"query": "ASK {}"})
        assert r.status_code == 502 and store in r.json()["error"]
        r = httpx.get(base + "/health")
        assert r.status_code == 502 and "cannot reach the store" in r.json()["error"]
    finally:
        stop_server(proc)


def test_a_store_url_that_is_not_http_is_refused():
    from sss_kb.store import KnowledgeBaseError

    with pytest.raises(KnowledgeBaseError, match="not an http"):
        KnowledgeBase(store="/srv/kb")


@pytest.mark.e2e
def test_the_compose_file_runs_sss_on_its_oxigraph_service(tmp_path):
    """docker/compose.yaml's two commands, run here as they are with local ports and paths (no Docker daemon
    in the test): the Oxigraph service, and SSS keeping its knowledge base in it."""
    import yaml
    from conftest import BIN, ROOT, free_port, start_server

    compose = yaml.safe_load((ROOT / "docker" / "compose.yaml").read_text())
    services = compose["services"]
    oxigraph_cmd, sss_cmd = services["oxigraph"]["command"], services["sss"]["command"]
    assert services["sss"]["depends_on"] == ["oxigraph"]
    ox_port, sss_port = free_port(), free_port()
    local = {"/store": str(tmp_path / "store"), "0.0.0.0:7878": f"127.0.0.1:{ox_port}",
             "http://oxigraph:7878": f"http://127.0.0.1:{ox_port}", "0.0.0.0": "127.0.0.1", "8000": str(sss_port)}
    oxigraph = start_server([str(BIN / oxigraph_cmd[0]), *[local.get(a, a) for a in oxigraph_cmd[1:]]],
                            f"http://127.0.0.1:{ox_port}/")
    try:
        sss = start_server([str(BIN / sss_cmd[0]), *[local.get(a, a) for a in sss_cmd[1:]]],
                           f"http://127.0.0.1:{sss_port}/health")
        try:
            health = httpx.get(f"http://127.0.0.1:{sss_port}/health", params={"quads": "true"}).json()
            assert health["store"] == f"http://127.0.0.1:{ox_port}" and health["quads"] > 1000
        finally:
            stop_server(sss)
    finally:
        stop_server(oxigraph)
    dockerfile = (ROOT / "docker" / "Dockerfile").read_text()
    copied = [w for line in dockerfile.splitlines() if line.startswith("COPY ") for w in line.split()[1:-1]]
    assert copied and all((ROOT / w).exists() for w in copied), copied
    assert '".[store]"' in dockerfile   # the image has the oxigraph command the compose file runs


def test_a_store_without_oxigraphs_union_is_read_through_its_graphs(oxigraph_server):
    """``union="graphs"``, for stores without Oxigraph's union-default-graph: the named graphs as the dataset."""
    from sss_kb.store import RemoteStore

    httpx.post(oxigraph_server + "/update", content=b"DROP ALL", headers={"content-type": "application/sparql-update"})
    kb = KnowledgeBase(store=RemoteStore(oxigraph_server, union="graphs"))
    kb.update("INSERT DATA { GRAPH <urn:a> { <urn:x> <urn:p> 1 } GRAPH <urn:b> { <urn:y> <urn:p> 2 } }")
    assert sorted(r[0].value for r in kb.query("SELECT ?s WHERE { ?s <urn:p> ?o }")) == ["urn:x", "urn:y"]
    assert [r[0].value for r in kb.query("SELECT ?g WHERE { GRAPH ?g { <urn:y> ?p ?o } }")] == ["urn:b"]
    kb.close()


@pytest.mark.e2e
def test_a_server_on_a_remote_store_keeps_more_queries_in_flight(oxigraph_server):
    """Each query to a remote store waits on the network: as many threads as cores would hold the server to
    that many requests at a time (bench/server_load.py measures the difference)."""
    import os

    from sss_kb.api import create_app
    from sss_kb.api.app import REMOTE_QUERY_THREADS
    from sss_kb.store import RemoteStore

    remote = create_app(KnowledgeBase(store=RemoteStore(oxigraph_server)))
    embedded = create_app()
    assert remote.state.query_threads.threads == REMOTE_QUERY_THREADS > (os.cpu_count() or 2)
    assert embedded.state.query_threads.threads == max(2, os.cpu_count() or 2)
    assert create_app(query_threads=3).state.query_threads.threads == 3
    for app in (remote, embedded):
        app.state.query_threads.close()


def test_a_remote_rescan_commits_in_one_request_and_a_query_is_one_request(store, monkeypatch):
    """A remote store takes an ingest as one SPARQL Update request, one transaction in the store: no staging
    graph is written there, so that a query is one request, and no other process's query meets one."""
    from sss_kb.ingest import ingest_model
    from sss_kb.store import RemoteStore

    rooms = [SemanticObject(id=i, area_class="building", bbox_min=[10.0 * i, 0, 0], bbox_max=[10.0 * i + 8, 8, 6],
                            points=500, centroid=[10.0 * i + 4, 4, 3]) for i in range(5)]
    first = SemanticModel(source="five houses", objects=rooms)
    lowered = SemanticModel(source="five houses, rescanned", objects=[
        SemanticObject(id=o.id, area_class=o.area_class, bbox_min=o.bbox_min, bbox_max=[*o.bbox_max[:2], 4.0],
                       points=o.points, centroid=o.centroid) for o in rooms])
    kb = KnowledgeBase(store=store)
    kb.ensure_ontology()
    ingest_model(kb, first, time="2026-05-04T09:30:00Z")
    sent = []
    real_send = RemoteStore._send

    def counted(self, method, url, **kwargs):
        sent.append((url.rsplit("/", 1)[-1], kwargs.get("content", b"")))
        return real_send(self, method, url, **kwargs)

    monkeypatch.setattr(RemoteStore, "_send", counted)
    again = ingest_model(kb, lowered, time="2026-05-04T11:30:00Z")
    assert again.site["matched"] == 5
    writes = [body for endpoint, body in sent if endpoint in ("update", "store")]
    assert writes and all(b"/graph/staging/" not in body for body in writes), "a staging graph in the store"
    assert not [g for g in graphs_in(store) if "/graph/staging/" in g]
    heights = oxigraph_select(store, "SELECT DISTINCT ?z { GRAPH <https://w3id.org/sss/graph/site> "
                                     "{ ?b <https://w3id.org/sss/ontology#maxZ> ?z } }")
    assert [float(r["z"]) for r in heights] == [4.0], "the site graph is not the rescan's"
    sent.clear()
    assert len(list(kb.query("SELECT DISTINCT ?b WHERE { ?b a <https://w3id.org/sss/ontology#Building> }"))) >= 5
    assert [endpoint for endpoint, _ in sent] == ["query"]
    kb.close()

"""Queries answered on the event loop: only those measured quick on the same data, with the same answers."""

import json

import pyoxigraph as ox
import pytest
from conftest import TOKEN, CountingThreads
from fastapi.testclient import TestClient
from hypothesis import given, settings
from hypothesis import strategies as st

from sss_kb.api import create_app
from sss_kb.api.quick_queries import QuickQueries
from sss_kb.results import solutions_json
from sss_kb.rules import run_rules
from sss_kb.store import KnowledgeBase, QueryError
from sss_kb.store.sparql_text import solution_limit

SSS = "https://w3id.org/sss/ontology#"
BUILDINGS = f"SELECT ?b WHERE {{ ?b a <{SSS}Building> }} ORDER BY ?b LIMIT 3"
ACCEPTS = ["application/sparql-results+json", "application/sparql-results+xml", "text/csv",
           "text/tab-separated-values", ""]


@pytest.fixture
def app():
    from sss_kb.demo import load_demo_scene

    kb = KnowledgeBase()
    load_demo_scene(kb)
    # no kept answers (tests/test_answers.py): a repeated request would be answered from them
    app = create_app(kb, token=TOKEN, max_result_rows=20, answer_cache_bytes=0)
    app.state.query_threads = CountingThreads(app.state.query_threads)
    return app


def test_a_query_measured_quick_runs_on_the_event_loop_until_the_data_changes(app):
    client, threads = TestClient(app), app.state.query_threads
    first = client.get("/sparql", params={"query": BUILDINGS})
    assert first.status_code == 200 and threads.handed == 1
    again = [client.get("/sparql", params={"query": BUILDINGS}) for _ in range(3)]
    assert threads.handed == 1, "a query measured quick on the same data goes to a thread again"
    assert all(r.content == first.content and r.headers["content-type"] == first.headers["content-type"]
               for r in again)
    # another Accept header, another dataset, another base IRI: another request, measured on its own
    client.get("/sparql", params={"query": BUILDINGS}, headers={"accept": "text/csv"})
    client.get("/sparql", params={"query": BUILDINGS, "default-graph-uri": "urn:nowhere"})
    client.get("/sparql", params={"query": BUILDINGS}, headers={"host": "kb.example.org"})
    assert threads.handed == 4
    # a write: the next run is measured again on the new data, and sees it
    r = client.post("/update", content=f"INSERT DATA {{ GRAPH <urn:g> {{ <urn:a0> a <{SSS}Building> }} }}",
                    headers={"content-type": "application/sparql-update", "authorization": f"Bearer {TOKEN}"})
    assert r.status_code == 204
    after = client.get("/sparql", params={"query": BUILDINGS})
    assert threads.handed == 5 and "urn:a0" in after.text
    client.get("/sparql", params={"query": BUILDINGS})
    assert threads.handed == 5


def test_posted_queries_take_the_same_path(app):
    client, threads = TestClient(app), app.state.query_threads
    answers = [client.post("/sparql", content=BUILDINGS, headers={"content-type": "application/sparql-query"})
               for _ in range(3)]
    assert threads.handed == 1 and len({a.content for a in answers}) == 1


@pytest.mark.parametrize("query", [
    BUILDINGS,
    "SELECT ?c (COUNT(*) AS ?n) WHERE { ?s a ?c } GROUP BY ?c ORDER BY ?c LIMIT 5",
    "SELECT ?x ?y WHERE { VALUES (?x ?y) { (1 UNDEF) (\"é\\\"\\n\\t\"@fr <urn:y>) (UNDEF \"2\"^^<urn:t>) } }",
    "ASK { ?s ?p ?o }",
    "CONSTRUCT { ?s a ?c } WHERE { ?s a ?c } ORDER BY ?s LIMIT 4",
])
@pytest.mark.parametrize("accept", ACCEPTS + ["text/turtle"])
def test_the_event_loop_answers_as_a_thread_does(app, query, accept):
    client = TestClient(app)
    on_thread = client.get("/sparql", params={"query": query}, headers={"accept": accept})
    inline = client.get("/sparql", params={"query": query}, headers={"accept": accept})
    assert (inline.status_code, inline.headers.get("content-type"), inline.content) == \
           (on_thread.status_code, on_thread.headers.get("content-type"), on_thread.content)


def test_the_row_limit_holds_and_big_answers_stay_on_the_threads(app):
    client, threads = TestClient(app), app.state.query_threads
    # 11 rows: within the limit of 20, but more than half of it, so never on the event loop
    eleven = "SELECT ?n WHERE { VALUES ?n { 1 2 3 4 5 6 7 8 9 10 11 } }"
    for _ in range(3):
        r = client.get("/sparql", params={"query": eleven})
        assert r.status_code == 200 and len(r.json()["results"]["bindings"]) == 11
    assert threads.handed == 3
    over = "SELECT ?n WHERE { VALUES ?n { " + " ".join(map(str, range(21))) + " } }"
    assert [client.get("/sparql", params={"query": over}).status_code for _ in range(3)] == [413] * 3


def test_refused_and_failed_queries_are_not_remembered(app):
    client, threads = TestClient(app), app.state.query_threads
    for _ in range(2):
        assert client.get("/sparql", params={"query": "SELECT * WHERE {"}).status_code == 400
        assert client.get("/sparql", params={"query": BUILDINGS},
                          headers={"accept": "text/html"}).status_code == 406
    assert threads.handed == 4


def test_off_with_zero_and_for_a_remote_store(oxigraph_server):
    off = create_app(KnowledgeBase(), inline_query_ms=0, answer_cache_bytes=0)
    off.state.query_threads = CountingThreads(off.state.query_threads)
    for _ in range(3):
        TestClient(off).get("/sparql", params={"query": "ASK {}"})
    assert off.state.query_threads.handed == 3
    remote = create_app(KnowledgeBase(store=oxigraph_server))
    remote.state.query_threads = CountingThreads(remote.state.query_threads)
    for _ in range(3):
        TestClient(remote).get("/sparql", params={"query": "ASK {}"})
    assert remote.state.query_threads.handed == 3


def test_a_query_that_grew_slow_goes_back_to_the_threads():
    quick = QuickQueries(inline_ms=1)
    quick.measured("q", generation=0, cpu_s=0.0005, rows=1)
    assert quick.allows("q", 0, max_rows=10)
    quick.forget("q")
    assert not quick.allows("q", 0, max_rows=10)
    quick.measured("q", generation=0, cpu_s=0.0011, rows=1)
    assert not quick.allows("q", 0, max_rows=10)


def test_the_record_is_bounded():
    quick = QuickQueries(size=3)
    for k in range(5):
        quick.measured(k, generation=0, cpu_s=0.0001, rows=1)
    assert [quick.allows(k, 0, 10) for k in range(5)] == [False, False, True, True, True]
    with pytest.raises(ValueError, match="inline_ms"):
        QuickQueries(inline_ms=-1)


def test_every_write_counts_in_the_generation(tmp_path):
    kb = KnowledgeBase(tmp_path / "kb")
    seen = [kb.generation]

    def wrote():
        seen.append(kb.generation)
        return seen[-1] > seen[-2]

    kb.ensure_ontology()
    assert wrote()
    kb.update(f"INSERT DATA {{ GRAPH <urn:g> {{ <urn:b> a <{SSS}ResidentialBuilding> }} }}")
    assert wrote()
    kb.load_data(b'<urn:c> <urn:p> "1" .', "nt", graph="urn:scan")
    assert wrote()
    kb.load_data(b'<urn:c> <urn:p> "2" .', "nt", graph="urn:scan", replace=True)
    assert wrote()
    kb.put_graph("urn:h", b'<urn:d> <urn:p> "3" .', "nt")
    assert wrote()
    kb.post_graph("urn:h", [(b'<urn:d> <urn:p> "4" .', "nt")])
    assert wrote()
    kb.delete_graph("urn:h")
    assert wrote()
    run_rules(kb)
    assert wrote()
    with pytest.raises(QueryError):
        kb.update("INSERT DATA { <urn:x> <urn:p> }")   # refused by the engine: counted all the same
    assert wrote()
    kb.query("SELECT * WHERE { ?s ?p ?o }")
    assert not wrote(), "a query is not a write"


terms = st.one_of(
    st.builds(lambda s: ox.Literal(s), st.text()),
    st.builds(lambda s, lang: ox.Literal(s, language=lang), st.text(), st.sampled_from(["en", "de-CH", "fr"])),
    st.builds(lambda s: ox.Literal(s, datatype=ox.NamedNode("http://www.w3.org/2001/XMLSchema#decimal")),
              st.text(alphabet="0123456789.", min_size=1)),
    st.builds(lambda s: ox.NamedNode("urn:x:" + s), st.text(alphabet="abcdefghijklmnopqrstuvwxyz0123456789-_~",
                                                             max_size=12)),
    st.none(),
)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(terms, terms), max_size=6))
def test_the_threads_json_is_oxigraphs_to_the_byte(rows):
    """The rows a thread reads and writes as JSON, and the same rows written by Oxigraph on the event loop."""
    store = ox.Store()
    values = " ".join("(" + " ".join("UNDEF" if t is None else str(t) for t in row) + ")" for row in rows)
    result = store.query(f"SELECT ?a ?b WHERE {{ VALUES (?a ?b) {{ {values} }} }}")
    by_oxigraph = result.serialize(format=ox.QueryResultsFormat.JSON)
    read = [[sol["a"], sol["b"]] for sol in store.query(f"SELECT ?a ?b WHERE {{ VALUES (?a ?b) {{ {values} }} }}")]
    ours = solutions_json(["a", "b"], read)
    assert json.loads(ours) == json.loads(by_oxigraph)
    assert ours == by_oxigraph


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 10**6), st.one_of(st.none(), st.integers(0, 10**6)), st.booleans(), st.booleans())
def test_a_selects_own_limit_is_read_from_its_text(inner, outer, offset, decoy):
    """The LIMIT that bounds the rows: the outer query's, not a subquery's, a string's or a comment's."""
    where = f"{{ {{ SELECT ?s WHERE {{ ?s ?p ?o }} LIMIT {inner} }} "
    where += '?s <urn:note> "LIMIT 7" . # LIMIT 8\n }' if decoy else "}"
    query = f"SELECT ?s WHERE {where} ORDER BY ?s" + (f" LIMIT {outer}" if outer is not None else "")
    query += " OFFSET 3" if offset else ""
    assert solution_limit(query) == outer
    if outer is not None and outer <= 50:   # Oxigraph reads it so: no more rows than that
        store = ox.Store()
        store.extend([ox.Quad(ox.NamedNode(f"urn:s{k}"), ox.NamedNode("urn:p"), ox.Literal(k)) for k in range(60)])
        assert len(list(store.query(query))) <= outer

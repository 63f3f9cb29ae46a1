"""Answers kept for the same request on the same data: the same bytes until a write, never a stale one."""

import asyncio

import httpx
import pytest
from conftest import TOKEN, CountingThreads
from fastapi.testclient import TestClient
from hypothesis import given, settings
from hypothesis import strategies as st

from sss_kb.api import create_app
from sss_kb.api.answers import KeptAnswers, repeatable
from sss_kb.store import KnowledgeBase

SSS = "https://w3id.org/sss/ontology#"
BUILDINGS = f"SELECT ?b WHERE {{ ?b a <{SSS}Building> }} ORDER BY ?b"
WRITE = {"authorization": f"Bearer {TOKEN}"}


def counted(data=None, **options):
    """The app, with every query it runs on a thread (none on the event loop), where it is counted."""
    app = create_app(data, inline_query_ms=0, **options)
    app.state.query_threads = CountingThreads(app.state.query_threads)
    return app


@pytest.fixture
def app():
    from sss_kb.demo import load_demo_scene

    kb = KnowledgeBase()
    load_demo_scene(kb)
    return counted(kb, token=TOKEN)


def insert(client, subject: str) -> None:
    r = client.post("/update", content=f"INSERT DATA {{ GRAPH <urn:g> {{ <{subject}> a <{SSS}Building> }} }}",
                    headers={**WRITE, "content-type": "application/sparql-update"})
    assert r.status_code == 204


def test_the_same_request_is_answered_from_the_kept_bytes_until_a_write(app):
    client, threads = TestClient(app), app.state.query_threads
    first = client.get("/sparql", params={"query": BUILDINGS})
    again = [client.get("/sparql", params={"query": BUILDINGS}) for _ in range(3)]
    assert threads.handed == 1, "a kept answer was run again"
    assert all((r.status_code, r.headers["content-type"], r.content) ==
               (200, first.headers["content-type"], first.content) for r in again)
    insert(client, "urn:new-building")
    after = client.get("/sparql", params={"query": BUILDINGS})
    assert threads.handed == 2 and "urn:new-building" in after.text and "urn:new-building" not in first.text
    # a write through each of the other ways in: the Graph Store Protocol, the rules
    r = client.put("/store", params={"graph": "urn:h"}, content=f"<urn:gsp> a <{SSS}Building> .".encode(),
                   headers={**WRITE, "content-type": "text/turtle"})
    assert r.status_code == 201
    assert "urn:gsp" in client.get("/sparql", params={"query": BUILDINGS}).text
    assert client.post("/rules/run", headers=WRITE).status_code == 200
    rule_fact = f"ASK {{ <urn:gsp> <{SSS}ugvPassable> false }}"
    assert client.get("/sparql", params={"query": rule_fact}).json()["boolean"] is True
    assert threads.handed == 4


def test_each_accept_dataset_and_method_is_a_request_of_its_own(app):
    client, threads = TestClient(app), app.state.query_threads
    json_ = client.get("/sparql", params={"query": BUILDINGS})
    csv = client.get("/sparql", params={"query": BUILDINGS}, headers={"accept": "text/csv"})
    empty = client.get("/sparql", params={"query": BUILDINGS, "default-graph-uri": "urn:nowhere"})
    assert threads.handed == 3
    assert csv.headers["content-type"].startswith("text/csv") and csv.content != json_.content
    assert empty.json()["results"]["bindings"] == []
    posted = client.post("/sparql", content=BUILDINGS, headers={"content-type": "application/sparql-query"})
    assert posted.content == json_.content and threads.handed == 3   # the same request, by POST


def test_refusals_and_queries_that_may_answer_otherwise_are_not_kept(app):
    client, threads, kept = TestClient(app), app.state.query_threads, app.state.kept_answers
    for _ in range(2):
        assert client.get("/sparql", params={"query": BUILDINGS}, headers={"accept": "text/html"}).status_code == 406
        assert client.get("/sparql", params={"query": "SELECT (UUID() AS ?u) WHERE {}"}).status_code == 200
    assert threads.handed == 4 and len(kept) == 0
    uuids = {client.get("/sparql", params={"query": "SELECT (STRUUID() AS ?u) WHERE {}"}).text for _ in range(2)}
    assert len(uuids) == 2


def test_an_answer_over_the_row_limit_is_never_kept():
    kb = KnowledgeBase()
    app = counted(kb, max_result_rows=5)
    client = TestClient(app)
    over = "SELECT ?n WHERE { VALUES ?n { 1 2 3 4 5 6 } }"
    assert [client.get("/sparql", params={"query": over}).status_code for _ in range(2)] == [413, 413]
    assert app.state.query_threads.handed == 2


def test_off_with_zero_and_for_a_remote_store(oxigraph_server):
    off = counted(KnowledgeBase(), answer_cache_bytes=0)
    remote = counted(KnowledgeBase(store=oxigraph_server))
    for app in (off, remote):
        for _ in range(3):
            assert TestClient(app).get("/sparql", params={"query": "ASK {}"}).status_code == 200
        assert app.state.query_threads.handed == 3
    assert len(remote.state.kept_answers) == 0
    # off: the same request beside itself runs again too
    off.state.query_threads = Slow(off.state.query_threads.threads)
    answers = asyncio.run(_together(off, 4, params={"query": "ASK {}"}))
    assert [r.status_code for r in answers] == [200] * 4 and off.state.query_threads.handed == 4


def test_volatile_functions_are_found_in_any_case():
    assert not repeatable("SELECT (rand() AS ?r) {}")
    assert not repeatable("SELECT ?x { BIND (BNODE () AS ?x) }")
    assert not repeatable("SELECT ?t { BIND(Now() AS ?t) }")
    assert repeatable("SELECT ?random ?nowhere { ?random <urn:uuid> ?nowhere }")


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 6), st.integers(0, 2), st.binary(max_size=40)), max_size=60),
       st.integers(0, 120), st.integers(0, 50))
def test_the_kept_answers_stay_within_their_budget_and_are_the_last_given(puts, budget, largest):
    kept = KeptAnswers(max_bytes=budget, max_answer_bytes=largest)
    last = {}
    for key, generation, body in puts:
        kept.put(key, generation, body, "text/plain")
        if budget and len(body) <= min(largest, budget):   # else refused, and what was kept stays
            last[key] = (generation, body)
        assert kept.bytes == sum(len(b) for _, b, _ in kept._kept.values()) <= budget
    for key, (generation, body) in last.items():
        hit = kept.get(key, generation)
        assert hit is None or hit == (body, "text/plain"), "an answer other than the last one kept"
        assert kept.get(key, generation + 1) is None


class Slow(CountingThreads):
    """Query threads that take a moment before each query, so that requests overlap."""

    async def run(self, fn, timeout):
        self.handed += 1
        await asyncio.sleep(0.2)
        return await self.threads.run(fn, timeout)


async def _together(app, n: int, **request) -> list:
    transport = httpx.ASGITransport(app=app)
    async with httpx.AsyncClient(transport=transport, base_url="http://kb") as client:
        return await asyncio.gather(*(client.get("/sparql", **request) for _ in range(n)))


def test_requests_that_come_while_the_same_one_runs_wait_for_its_answer(app):
    app.state.query_threads = Slow(app.state.query_threads.threads)
    answers = asyncio.run(_together(app, 8, params={"query": BUILDINGS}))
    assert app.state.query_threads.handed == 1, "the same request ran more than once at the same time"
    assert {(r.status_code, r.content) for r in answers} == {(200, answers[0].content)}
    # a run that gives nothing to keep: each waiting request runs it itself, and gets its own answer
    refused = asyncio.run(_together(app, 4, params={"query": BUILDINGS}, headers={"accept": "text/html"}))
    assert [r.status_code for r in refused] == [406] * 4 and app.state.query_threads.handed == 5

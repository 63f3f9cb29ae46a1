"""A real `sss serve` under load: 16 clients ask the command post's questions while a scan is ingested
as a job and graphs are written beside it. No request fails, every answer is a state the knowledge base
was in (never half an ingest), and afterwards the knowledge base holds exactly what was written."""

import threading
import time
from collections import Counter

import httpx
import pytest
from conftest import WRITE, serve_sss, stop_server

from extractors.io import write_cloud
from sss_kb.vocab import SPARQL_PREFIXES

SSS = "https://w3id.org/sss/ontology#"
DATA = "https://w3id.org/sss/data/"
LEVELS = ("Collapsed", "HeavilyDamaged", "Undamaged")
CLIENTS = 16
PUTS = 30
PER_PUT = 10
SEED = 200

BUILDINGS = SPARQL_PREFIXES + "SELECT (COUNT(DISTINCT ?b) AS ?n) WHERE { ?b a sss:Building }"
QUESTIONS = [
    SPARQL_PREFIXES + "SELECT ?b WHERE { ?b sss:hasDamageLevel sss:Collapsed } LIMIT 10",
    SPARQL_PREFIXES + """SELECT ?d (COUNT(?b) AS ?n) WHERE { ?b sss:hasDamageLevel ?d }
                         GROUP BY ?d ORDER BY ?d""",
    BUILDINGS,
]


def buildings_turtle(prefix: str, n: int) -> str:
    return "".join(f"<{DATA}{prefix}-{i}> a <{SSS}Building> ; <{SSS}hasDamageLevel> <{SSS}{LEVELS[i % 3]}> ;"
                   f" <{SSS}isChecked> false .\n" for i in range(n))


def graph_lines(base: str, graph: str) -> set[str]:
    r = httpx.get(base + "/store", params={"graph": graph}, headers={"accept": "application/n-triples"}, timeout=60)
    assert r.status_code == 200, r.text
    return {line for line in r.text.splitlines() if line.strip()}


def expected_lines(turtle: str) -> set[str]:
    import pyoxigraph as ox

    return {str(t) + " ." for t in ox.parse(turtle.encode(), format=ox.RdfFormat.TURTLE)}


@pytest.fixture(scope="module")
def laz(small_scan, tmp_path_factory):
    path = tmp_path_factory.mktemp("cloud") / "scan.laz"
    write_cloud(small_scan.cloud, path)
    return path.read_bytes()


@pytest.mark.e2e
@pytest.mark.slow
def test_queries_under_an_ingest_and_writes_all_answer_and_nothing_is_lost(tmp_path, laz):
    base, proc = serve_sss(tmp_path / "kb", "--max-upload-mb", 64)
    try:
        seed = buildings_turtle("seed", SEED)
        r = httpx.put(base + "/store", params={"graph": DATA + "graph/seed"}, content=seed.encode(),
                      headers={**WRITE, "content-type": "text/turtle"})
        assert r.status_code in (201, 204), r.text
        writing = threading.Event()
        writing.set()
        seen: list[list[int]] = [[] for _ in range(CLIENTS)]
        failures: Counter = Counter()

        def client(k: int) -> None:
            with httpx.Client(base_url=base, timeout=120) as http:
                i = k
                while writing.is_set():
                    query = QUESTIONS[i % len(QUESTIONS)]
                    i += 1
                    r = http.get("/sparql", params={"query": query},
                                 headers={"accept": "application/sparql-results+json"})
                    if r.status_code != 200:
                        failures[(r.status_code, r.text[:200])] += 1
                        continue
                    rows = r.json()["results"]["bindings"]
                    if query is BUILDINGS:
                        seen[k].append(int(rows[0]["n"]["value"]))

        clients = [threading.Thread(target=client, args=(k,)) for k in range(CLIENTS)]
        for t in clients:
            t.start()
        job = httpx.post(base + "/ingest", params={"format": "laz", "name": "scan.laz",
                                                   "time": "2026-05-04T09:30:00Z"},
                         content=laz, headers=WRITE, timeout=120)
        assert job.status_code == 202, job.text
        written = {}
        for p in range(PUTS):
            graph, turtle = f"{DATA}graph/load-{p}", buildings_turtle(f"load-{p}", PER_PUT)
            r = httpx.put(base + "/store", params={"graph": graph}, content=turtle.encode(),
                          headers={**WRITE, "content-type": "text/turtle"}, timeout=120)
            assert r.status_code == 201, r.text
            written[graph] = turtle
            time.sleep(0.05)
        deadline = time.monotonic() + 600
        while (done := httpx.get(f"{base}/jobs/{job.json()['id']}").json())["status"] not in ("done", "failed"):
            assert time.monotonic() < deadline, done
            time.sleep(0.2)
        time.sleep(0.5)   # the clients' last answers are of the final state
        writing.clear()
        for t in clients:
            t.join()

        assert not failures, failures
        assert done["status"] == "done", done["error"]
        scan_buildings = done["result"]["classes"]["Building"]
        assert scan_buildings > 0
        final = SEED + PUTS * PER_PUT + scan_buildings
        states = {SEED + PER_PUT * k + scan for k in range(PUTS + 1) for scan in (0, scan_buildings)}
        answers = [n for s in seen for n in s]
        assert len(answers) >= CLIENTS and set(answers) <= states, sorted(set(answers) - states)
        for s in seen:   # writes only add: each client's counts never fall, and end at the final state
            assert s == sorted(s) and s[-1] == final, s[-5:]

        assert graph_lines(base, DATA + "graph/seed") == expected_lines(seed)
        for graph, turtle in written.items():
            assert graph_lines(base, graph) == expected_lines(turtle)
        count = httpx.get(base + "/sparql", params={"query": BUILDINGS},
                          headers={"accept": "application/sparql-results+json"}).json()
        assert int(count["results"]["bindings"][0]["n"]["value"]) == final
        objects = httpx.get(base + "/objects", params={"area": "building"}).json()
        assert objects["count"] == scan_buildings
        listed = httpx.get(base + "/graphs").json()["graphs"]
        assert set(written) | {DATA + "graph/seed"} <= set(listed)
        assert not [g for g in listed if "/graph/staging/" in g]
    finally:
        stop_server(proc)

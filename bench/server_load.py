"""Server load benchmark: concurrent command-post queries against `sss serve`, beside `oxigraph serve`.

Both servers hold the same knowledge base (the ontology and ``rules_scene(N)`` with the rules' facts),
on disk, and run as subprocesses on 127.0.0.1. For each command-post query, wrk (Debian's ``wrk``,
which ``make bench`` installs) keeps C connections busy with it for D seconds; the table gives
requests per second, p50 and p95 latency and the non-2xx answers, and SSS's throughput as a share of
Oxigraph's on the same query in the same run. wrk is a C program: a Python client on the same two
cores would cap both servers at its own speed.
Every comparison runs on the same data in both servers; last, SSS runs while a stream of small
ingests (``POST /graphs``, one document each) goes on beside the queries, and afterwards the knowledge
base must hold every ingested triple (and each ingest's provenance record), and no request may have
failed. The baseline is ``oxigraph serve --union-default-graph``: the engine SSS embeds, with no
Python in front of it.

SSS alone and Oxigraph take turns (``--rounds``), and SSS's share is the median of the turns' shares;
a query too slow for a turn to hold five rounds of the clients' requests gets one turn of ``--seconds``.
Every client sends the same request, as a command post's tablets do, so SSS answers most of them
from the answer it keeps until the next write (``sss_kb/api/answers.py``); the ingests at the end
make those answers old every few tens of milliseconds. Then SSS runs again with every answer
computed (``--answer-cache-mb 0``), taking turns with Oxigraph the same way: that row is the engine
and the server's own cost, and the one to set beside Oxigraph on the heavy queries. Last,
``sss serve --store`` runs in front of that same Oxigraph server, so that every query runs in the
oxigraph binary, and takes turns with it the same way. The rows with every answer computed run on
the allocator ``sss serve`` chooses (jemalloc when the machine has it) and on the C library's.

    python bench/server_load.py [--buildings 20000] [--clients 16] [--seconds 20] [--rounds 4] [--rate 300]
"""

from __future__ import annotations

import argparse
import asyncio
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx
import pyoxigraph as ox

from sss_kb.rules import run_rules
from sss_kb.rules.scenes import rules_scene
from sss_kb.store import KnowledgeBase
from sss_kb.vocab import SPARQL_PREFIXES

from timing import markdown_table  # bench/timing.py: the script's own folder is on the path

BIN = Path(sys.executable).parent
TOKEN = "bench-token"
GRAPH = "https://w3id.org/sss/graph/ingest/load-scene"
QUERIES = {
    "collapsed buildings, LIMIT 10": "SELECT ?b WHERE { ?b sss:hasDamageLevel sss:Collapsed } LIMIT 10",
    "unchecked by victim probability": """SELECT ?b ?p WHERE { ?b sss:victimProbability ?p ;
        sss:isChecked false . ?p sss:victimProbabilityRank ?r } ORDER BY DESC(?r) LIMIT 20""",
    "buildings per damage level": """SELECT ?d (COUNT(?b) AS ?n) WHERE { ?b sss:hasDamageLevel ?d }
        GROUP BY ?d ORDER BY ?d""",
}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait(url: str, proc: subprocess.Popen, timeout: float = 120) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"{url}: the server exited with {proc.returncode}")
        try:
            httpx.get(url, timeout=2)
            return
        except httpx.TransportError:
            time.sleep(0.2)
    raise TimeoutError(url)


def build(n: int, folder: Path) -> tuple[Path, Path]:
    """The knowledge base of ``n`` buildings for SSS, and the same quads loaded into an Oxigraph store."""
    sss_dir, oxi_dir = folder / "sss", folder / "oxigraph"
    kb = KnowledgeBase(sss_dir)
    kb.ensure_ontology()
    nt, _ = rules_scene(n)
    kb.store.load(nt.encode(), format=ox.RdfFormat.N_TRIPLES, to_graph=ox.NamedNode(GRAPH))
    run_rules(kb)
    dump = kb.store.dump(format=ox.RdfFormat.N_QUADS)
    # both stores compacted before their servers open them, so that neither compacts during the run
    kb.store.optimize()
    kb.close()
    store = ox.Store(str(oxi_dir))
    store.load(dump, format=ox.RdfFormat.N_QUADS)
    store.optimize()
    store.flush()
    del store
    return sss_dir, oxi_dir


_REPORT = """
done = function(summary, latency, requests)
  io.write(string.format("SSS %d %f %f %f %d\\n", summary.requests, summary.duration / 1e6,
           latency:percentile(50) / 1e3, latency:percentile(95) / 1e3,
           summary.errors.status + summary.errors.connect + summary.errors.read + summary.errors.timeout))
end
"""


def paced(script: Path, clients: int, rate: float) -> Path:
    """The wrk script, each connection waiting ``clients / rate`` seconds on average between requests: about
    ``rate`` requests a second in all while answers are quick (wrk cannot hold a rate; the achieved one is
    reported)."""
    out = script.with_name(f"paced-{rate:g}.lua")
    # a uniform wait around the mean, so the connections do not fire together in bursts
    out.write_text(f"function delay() return math.random() * {2000 * clients / rate:.1f} end\n" + script.read_text())
    return out


def hammer(url: str, query: str, clients: int, seconds: float, script: Path) -> dict:
    """wrk with ``clients`` connections sending ``query`` for ``seconds``: the rate, p50 and p95 (ms), errors.
    Then it waits until the server has done the queries still queued when wrk stopped, so that they do not
    weigh on the next measurement."""
    try:
        return _hammer(url, query, clients, seconds, script)
    finally:
        httpx.get(url, params={"query": "ASK {}"}, timeout=3600)   # answered once the queue ahead is done


def _hammer(url: str, query: str, clients: int, seconds: float, script: Path) -> dict:
    target = str(httpx.URL(url, params={"query": SPARQL_PREFIXES + query}))
    out = subprocess.run(["wrk", f"-t{min(2, clients)}", f"-c{clients}", f"-d{seconds:g}s", "--timeout", "30s",
                          "-s", str(script),
                          "-H", "Accept: application/sparql-results+json", target],
                         capture_output=True, text=True, check=True).stdout
    n, took, p50, p95, errors = next(line for line in out.splitlines() if line.startswith("SSS ")).split()[1:]
    return {"rate": int(n) / float(took), "p50": float(p50), "p95": float(p95), "errors": int(errors)}


async def ingest_stream(base: str, seconds: float) -> tuple[int, int, int]:
    """Small ingests (10 buildings' facts each) one after the other for ``seconds``: (ingests, triples, errors)."""
    done = triples = errors = 0
    stop = time.monotonic() + seconds
    async with httpx.AsyncClient(timeout=60) as http:
        while time.monotonic() < stop:
            doc = "".join(f"<https://w3id.org/sss/data/load-{done}-{i}> a <https://w3id.org/sss/ontology#Building> ;"
                          f" <https://w3id.org/sss/ontology#isChecked> false .\n" for i in range(10))
            r = await http.post(base + "/graphs", content=doc.encode(), headers={
                "content-type": "text/turtle", "authorization": f"Bearer {TOKEN}"})
            if r.status_code == 201:
                triples += r.json()["triples"]
            else:
                errors += 1
            done += 1
            await asyncio.sleep(0.05)
    return done, triples, errors


def in_turns(oxigraph: str, sss: str, query: str, args, one_request_ms: float, script: Path) -> tuple[dict, dict]:
    """Oxigraph and SSS take turns on ``query``: both servers' merged runs, SSS's with its median share
    (``ratio``). A turn holds several rounds of the clients' requests, or there is one turn of --seconds."""
    wave_s = args.clients * one_request_ms / 1000 / (os.cpu_count() or 1)
    rounds = args.rounds if args.seconds / args.rounds >= 5 * wave_s else 1
    turns = [(hammer(oxigraph, query, args.clients, args.seconds / rounds, script),
              hammer(sss, query, args.clients, args.seconds / rounds, script)) for _ in range(rounds)]
    base_line, ours = merged([t[0] for t in turns]), merged([t[1] for t in turns])
    ours["ratio"] = statistics.median(b["rate"] / a["rate"] for a, b in turns)
    return base_line, ours


def merged(runs: list[dict]) -> dict:
    """Turns of one server as one measurement: the rate over all of them, the median p50 and p95, the errors."""
    return {"rate": statistics.mean(r["rate"] for r in runs), "p50": statistics.median(r["p50"] for r in runs),
            "p95": statistics.median(r["p95"] for r in runs), "errors": sum(r["errors"] for r in runs)}


def median_ms(run, times: int = 9) -> float:
    """The median wall time of ``run()`` in milliseconds, after one run to warm the caches."""
    run()
    took = []
    for _ in range(times):
        t0 = time.perf_counter()
        run()
        took.append((time.perf_counter() - t0) * 1000)
    return sorted(took)[times // 2]


def quads(base: str) -> int:
    return httpx.get(base + "/health", params={"quads": "true"}, timeout=60).json()["quads"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--buildings", type=int, default=20_000)
    ap.add_argument("--clients", type=int, default=16)
    ap.add_argument("--seconds", type=float, default=20.0, help="each measurement's length")
    ap.add_argument("--rounds", type=int, default=4, help="SSS alone and Oxigraph take turns this many times, "
                    "--seconds / --rounds each, so that a drift in the machine's speed weighs on both alike; one "
                    "turn for a query too slow to be answered many times in a turn")
    ap.add_argument("--rate", type=float, help="also send each query at about this many requests a second, "
                    "and report the latency at that rate")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="sss-load-") as tmp:
        sss_dir, oxi_dir = build(args.buildings, Path(tmp))
        with KnowledgeBase(sss_dir) as kb:   # the engine alone, in this process, before the server opens it
            in_process = {label: median_ms(lambda q=q: list(kb.query(SPARQL_PREFIXES + q)))
                          for label, q in QUERIES.items()}
        sss_port, oxi_port = free_port(), free_port()
        env = {**os.environ, "SSS_TOKEN": TOKEN}
        # no query time limit, as for oxigraph serve: a heavy query on a large site is measured, not stopped
        sss_cmd = [str(BIN / "sss"), "--data", str(sss_dir), "serve", "--port", str(sss_port), "--log-level",
                   "warning", "--query-timeout", "3600"]
        sss = subprocess.Popen(sss_cmd, env=env, stdout=subprocess.DEVNULL)
        oxi = subprocess.Popen([str(BIN / "oxigraph"), "serve", "--location", str(oxi_dir), "--bind",
                                f"127.0.0.1:{oxi_port}", "--union-default-graph"], stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
        try:
            sss_base, oxi_base = f"http://127.0.0.1:{sss_port}", f"http://127.0.0.1:{oxi_port}"
            wait(sss_base + "/health", sss)
            wait(oxi_base + "/", oxi)
            rows, checks, baselines = [], [], {}
            with httpx.Client(timeout=60) as http:
                over_http = {label: median_ms(lambda q=q: http.get(oxi_base + "/query", params={
                    "query": SPARQL_PREFIXES + q}).raise_for_status()) for label, q in QUERIES.items()}
            script = Path(tmp) / "report.lua"
            script.write_text(_REPORT)

            def restart(cmd: list[str], fast: str = "1", **extra: str) -> subprocess.Popen:
                sss.terminate()
                sss.wait(timeout=30)
                started = subprocess.Popen(cmd, env={**env, "SSS_QUERY_FAST_PATH": fast, **extra},
                                           stdout=subprocess.DEVNULL)
                wait(sss_base + "/health", started)
                return started

            def add_row(label: str, name: str, r: dict) -> None:
                share = "" if "ratio" not in r else f"{r['ratio']:.2f}"
                row = [label, name, f"{r['rate']:,.0f}", f"{r['p50']:.1f}", f"{r['p95']:.1f}", r["errors"], share]
                at = max((i for i, old in enumerate(rows) if old[0] == label), default=len(rows) - 1) + 1
                rows.insert(at, row)

            # Every comparison with Oxigraph runs before the ingests, on the same data in both servers.
            for label, query in QUERIES.items():
                base_line, alone = in_turns(oxi_base + "/query", sss_base + "/sparql", query, args,
                                            over_http[label], script)
                add_row(label, "oxigraph serve", base_line)
                add_row(label, "sss serve", alone)
                baselines[label] = base_line
            at_rate = []
            if args.rate:
                slow = paced(script, args.clients, args.rate)
                for label, query in QUERIES.items():
                    for name, url in (("oxigraph serve", oxi_base + "/query"), ("sss serve", sss_base + "/sparql")):
                        r = hammer(url, query, args.clients, args.seconds, slow)
                        at_rate.append([label, name, f"{r['rate']:,.0f}", f"{r['p50']:.1f}", f"{r['p95']:.1f}",
                                        r["errors"]])
            # every answer computed, none kept (sss_kb/api/answers.py off): what the engine and the server
            # cost, on the allocator sss serve chooses, then on the C library's (sss_kb/allocator.py)
            computed = ["--answer-cache-mb", "0"]
            for extra in ({}, {"SSS_ALLOCATOR": "system"}):
                sss = restart(sss_cmd + computed, **extra)
                malloc = httpx.get(sss_base + "/health", timeout=60).json()["allocator"]
                for label, query in QUERIES.items():
                    _, r = in_turns(oxi_base + "/query", sss_base + "/sparql", query, args, over_http[label], script)
                    add_row(label, f"sss serve, every answer computed ({malloc} malloc)", r)
            # the same with every query on a thread (sss_kb/api/quick_queries.py off), then also with
            # GET /sparql through FastAPI's routing (sss_kb/api/fast_query.py off)
            label, query = next(iter(QUERIES.items()))
            for name, extra, fast in (
                    ("sss serve, every answer computed on a thread", ["--inline-query-ms", "0"], "1"),
                    ("sss serve, on a thread and through the routing", ["--inline-query-ms", "0"], "0")):
                sss = restart(sss_cmd + computed + extra, fast)
                r = hammer(sss_base + "/sparql", query, args.clients, args.seconds, script)
                add_row(label, name, {**r, "ratio": r["rate"] / baselines[label]["rate"]})
            # SSS in front of the same Oxigraph server (--store): every query runs in the oxigraph binary
            remote_cmd = [str(BIN / "sss"), "--store", oxi_base, "serve", "--port", str(sss_port), "--log-level",
                          "warning", "--query-timeout", "3600"]
            sss = restart(remote_cmd)
            for label, query in QUERIES.items():
                _, r = in_turns(oxi_base + "/query", sss_base + "/sparql", query, args, over_http[label], script)
                add_row(label, "sss serve --store (that Oxigraph server)", r)
            # last, the ingests beside the queries, which make SSS's data differ from Oxigraph's
            sss = restart(sss_cmd)
            for label, query in QUERIES.items():
                before = quads(sss_base)
                with ThreadPoolExecutor(1) as pool:
                    ingesting = pool.submit(asyncio.run, ingest_stream(sss_base, args.seconds))
                    r = hammer(sss_base + "/sparql", query, args.clients, args.seconds, script)
                    ingests, triples, ingest_errors = ingesting.result()
                # each ingest adds its triples and its provenance record to the knowledge base, nothing else
                grown = quads(sss_base) - before
                checks.append((label, ingests, triples, ingest_errors, grown))
                add_row(label, "sss serve, ingests beside", {**r, "ratio": r["rate"] / baselines[label]["rate"]})
        finally:
            for p in (sss, oxi):
                p.terminate()
                p.wait(timeout=30)
    print(f"Concurrent queries over {args.buildings:,} buildings, {args.clients} clients, {args.seconds:g} s each:")
    print(markdown_table(["query", "server", "requests/s", "p50 ms", "p95 ms", "errors", "SSS / Oxigraph"], rows))
    if at_rate:
        print()
        print(f"Each query sent at about {args.rate:g} requests a second ({args.clients} connections, each waiting "
              f"{1000 * args.clients / args.rate:.0f} ms on average between requests):")
        print(markdown_table(["query", "server", "requests/s", "p50 ms", "p95 ms", "errors"], at_rate))
    print()
    print("One query at a time, median of 9 (the engine SSS embeds against the server it is compared with):")
    print(markdown_table(["query", "pyoxigraph in process, ms", "oxigraph serve over HTTP, ms"],
                         [[label, f"{in_process[label]:.2f}", f"{over_http[label]:.2f}"] for label in QUERIES]))
    print()
    print("Ingests beside the queries (POST /graphs, 10 buildings each):")
    print(markdown_table(["during", "ingests", "triples", "errors", "quads added"],
                         [[label, n, t, e, g] for label, n, t, e, g in checks]))
    bad = [c for c in checks if c[3] or c[4] < c[2]] + [r for r in rows + at_rate if r[5]]
    if bad:
        raise SystemExit(f"errors or lost writes under load: {bad}")


if __name__ == "__main__":
    main()

"""Ingest benchmark: a semantic model of N buildings into the knowledge base, as `sss ingest` stores it.

Times SSS's ingest (the mapping to RDF and the join to the site, then one transaction into Oxigraph,
in memory and on disk) in triples per second, the scan's graph and the site graph counted, beside
baselines on the same triples in the same run: rdflib parsing them into a Graph (the plain Python
way); Oxigraph loading the N-Triples in one transaction, leniently as SSS does and with no mapping
at all (the most an atomic ingest into it can do); Oxigraph's bulk loader (not atomic, so SSS does
not use it for an ingest); and the same triples as one SPARQL update's INSERT DATA (atomic, and able
to drop a graph in the same request). The target is 200,000 triples per second. Then a rescan of the
same site two hours later, every building 2 m lower, into the same in-memory store: its seconds with
every building joined to its individual (no new one) and its height loss recorded.

    python bench/ingest.py [--buildings 1000,10000,100000]
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time

import pyoxigraph as ox
import rdflib

from extractors.model import SemanticModel, SemanticObject
from sss_kb.ingest import ingest_model
from sss_kb.store import KnowledgeBase
from sss_kb.vocab import SITE_GRAPH

from timing import markdown_table  # bench/timing.py: the script's own folder is on the path

TIME = "2026-12-17T09:00:00Z"
RDFLIB_MAX = 1_000_000   # rdflib's graph of 100k buildings outgrows the machine's memory
RESCAN_TIME = "2026-12-17T11:00:00Z"


def row_of_buildings(n: int) -> SemanticModel:
    """n buildings in rows of 100, 12 m apart, each with its oriented box."""
    objs = []
    for i in range(n):
        x, y = 12.0 * (i % 100), 12.0 * (i // 100)
        objs.append(SemanticObject(id=i, area_class="building", bbox_min=[x, y, 0], bbox_max=[x + 10, y + 8, 6],
                                   points=900, centroid=[x + 5, y + 4, 3], obb_centre=[x + 5, y + 4, 3],
                                   obb_half=[5, 4, 3], obb_yaw_deg=0.0))
    return SemanticModel(source=f"bench: {n} buildings", objects=objs)


def measure(n: int) -> list[str]:
    model = row_of_buildings(n)
    memory = KnowledgeBase()
    memory.ensure_ontology()
    t = time.perf_counter()
    report = ingest_model(memory, model, time=TIME)
    in_memory = time.perf_counter() - t
    with tempfile.TemporaryDirectory(prefix="sss-bench-") as tmp:
        disk = KnowledgeBase(tmp)
        disk.ensure_ontology()
        t = time.perf_counter()
        ingest_model(disk, model, time=TIME)
        on_disk = time.perf_counter() - t
        disk.close()
    data = b"".join(memory.store.dump(format=ox.RdfFormat.N_TRIPLES, from_graph=ox.NamedNode(g))
                    for g in (report.graph, SITE_GRAPH))
    by_rdflib = None
    if report.triples <= RDFLIB_MAX:
        t = time.perf_counter()
        rdflib.Graph().parse(data=data, format="nt")
        by_rdflib = time.perf_counter() - t
    t = time.perf_counter()
    ox.Store().load(data, format=ox.RdfFormat.N_TRIPLES, to_graph=ox.NamedNode(report.graph), lenient=True)
    load = time.perf_counter() - t
    t = time.perf_counter()
    ox.Store().bulk_load(data, format=ox.RdfFormat.N_TRIPLES, to_graph=ox.NamedNode(report.graph))
    bulk = time.perf_counter() - t
    insert = f"INSERT DATA {{ GRAPH <{report.graph}> {{\n{data.decode('utf-8')}\n}} }}"
    t = time.perf_counter()
    ox.Store().update(insert)
    by_update = time.perf_counter() - t
    del insert
    k = report.triples + memory.graph_size(SITE_GRAPH)
    lower = SemanticModel(source=f"bench: {n} buildings, rescanned", objects=[
        dataclasses.replace(o, bbox_max=[o.bbox_max[0], o.bbox_max[1], 4.0]) for o in model.objects])
    t = time.perf_counter()
    again = ingest_model(memory, lower, time=RESCAN_TIME)
    rescan = time.perf_counter() - t
    joined = again.site["matched"] == n and again.site["new"] == 0 and len(again.site["height_loss"]) == n
    rate = lambda s: "not run at this size" if s is None else f"{k / s:,.0f}"  # noqa: E731
    return [f"{n:,}", f"{k:,}", f"{report.seconds['map']:.2f}", rate(in_memory), rate(on_disk), rate(by_rdflib),
            "" if by_rdflib is None else f"{by_rdflib / in_memory:.1f}", rate(load), f"{load / in_memory:.2f}",
            rate(bulk), rate(by_update), f"{rescan:.1f} s" + ("" if joined else " (NOT all joined)")]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--buildings", default="1000,10000,100000", help="model sizes, comma-separated")
    args = ap.parse_args(argv)
    rows = [measure(int(n)) for n in args.buildings.split(",")]
    print("Ingest, triples per second (the mapping's seconds included):")
    header = ["buildings", "triples", "mapping s", "SSS in memory", "SSS on disk", "rdflib parse (baseline)",
              "SSS in memory / rdflib", "Oxigraph load, one transaction", "SSS / Oxigraph load",
              "Oxigraph bulk load, in memory", "Oxigraph update, INSERT DATA", "rescan, in memory"]
    print(markdown_table(header, rows))


if __name__ == "__main__":
    main()

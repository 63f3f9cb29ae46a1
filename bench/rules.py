"""Rules and shapes benchmark: SSS's SHACL-AF runner on Oxigraph and its SHACL validation, against pySHACL.

The scene is ``sss_kb.rules.scenes.rules_scene``: buildings cycling through every combination of the
rules' inputs, every fourth with a worksite. On the same scene, in the same run:

- the rules to their fixpoint, with their provenance: SSS on Oxigraph in memory (a first run, and
  a rerun on the same store, whose terms Oxigraph has already stored), the same rules on Oxigraph
  on disk (a first run, and a rerun after one building is checked), and pySHACL's SHACL-AF engine
  (the baseline; it parses each rule's query again for every focus node, so it runs on the smaller
  scene only, and its time per building is compared);
- the SHACL shapes: SSS's validation (each constraint as one SPARQL SELECT on Oxigraph) against
  pySHACL with its own RDFS inference, on the asserted and inferred facts with a few violations.

Each engine's facts are compared with SSS's on the smaller scene.

    python bench/rules.py [--buildings 1000,10000] [--baseline 24] [--skip rules shapes]
"""

from __future__ import annotations

import argparse
import tempfile
import time

import pyoxigraph as ox
from rdflib.namespace import SH

from sss_kb.ontology import merged_graph
from sss_kb.rules import load_rules, run_rules, run_rules_pyshacl, shapes_path, validate_store
from sss_kb.rules.scenes import rules_scene
from sss_kb.store import KnowledgeBase
from sss_kb.vocab import INFERRED_GRAPH, INFERRED_PROVENANCE_GRAPH, SPARQL_PREFIXES

from timing import markdown_table  # bench/timing.py: the script's own folder is on the path

GRAPH = "https://w3id.org/sss/graph/ingest/rules-scene"


def scene(n: int, path=None) -> KnowledgeBase:
    kb = KnowledgeBase(path)
    kb.ensure_ontology()
    nt, _ = rules_scene(n)
    kb.store.load(nt.encode(), format=ox.RdfFormat.N_TRIPLES, to_graph=ox.NamedNode(GRAPH))
    return kb


def inferred(kb) -> set:
    import rdflib

    g = rdflib.Graph()
    for name in (INFERRED_GRAPH, INFERRED_PROVENANCE_GRAPH):
        g.parse(data=kb.store.dump(format=ox.RdfFormat.N_TRIPLES, from_graph=ox.NamedNode(name)), format="nt")
    return set(g)


def rules_row(n: int) -> list[str]:
    load_rules()   # the rule files parsed once, outside the times
    kb = scene(n)
    fresh = run_rules(kb)   # a store that has not seen the inferred facts' terms yet
    memory = run_rules(kb)
    with tempfile.TemporaryDirectory(prefix="sss-bench-") as tmp:
        disk = scene(n, tmp)
        first = run_rules(disk)
        b1 = "<https://w3id.org/sss/data/rules-scene/building-1>"
        disk.update(SPARQL_PREFIXES + f"""DELETE DATA {{ GRAPH <{GRAPH}> {{ {b1} sss:isChecked false }} }} ;
            INSERT DATA {{ GRAPH <{GRAPH}> {{
              {b1} sss:isChecked true ; sss:checkedAt "2026-12-13T12:00:00Z"^^xsd:dateTime }} }}""")
        rerun = run_rules(disk)
        disk.close()
    return [f"{n}", f"{memory.facts}", f"{memory.provenance}", f"{fresh.seconds:.2f}", f"{memory.seconds:.2f}",
            f"{first.seconds:.2f}", f"{rerun.seconds:.2f}"]


def shapes_row(n: int, onto) -> list[str]:
    import pyshacl
    import rdflib

    kb = scene(n)
    run_rules(kb)
    # one in ten of the buildings with a stated damage level gets a second one: something to report
    kb.update(SPARQL_PREFIXES + f"""INSERT {{ GRAPH <{GRAPH}> {{ ?b sss:hasDamageLevel sss:Collapsed }} }}
        WHERE {{ GRAPH <{GRAPH}> {{ ?b sss:hasDamageLevel ?d }}
                 FILTER (?d != sss:Collapsed && STRENDS(STR(?b), "7")) }}""")
    t = time.perf_counter()
    ours = validate_store(kb.store)
    ours_s = time.perf_counter() - t
    data = kb.data_graph(include_inferred=True)
    t = time.perf_counter()
    _, report, _ = pyshacl.validate(data, shacl_graph=rdflib.Graph().parse(shapes_path()), ont_graph=onto,
                                    inference="rdfs", allow_warnings=True)
    theirs_s = time.perf_counter() - t
    theirs = {(str(report.value(r, SH.focusNode)), str(report.value(r, SH.resultPath) or ""))
              for r in report.subjects(SH.resultSeverity, SH.Violation)}
    same = "yes" if theirs == {(v.focus, v.path or "") for v in ours} else "NO"
    return [f"{n}", f"{len(data)}", f"{len(ours)}", f"{ours_s:.2f}", f"{theirs_s:.2f}", f"{theirs_s / ours_s:.0f}",
            same]


def rules_tables(sizes: list[int], baseline: int, onto) -> None:
    print("Rules to their fixpoint, with provenance (seconds):")
    header = ["buildings", "facts", "provenance triples", "in memory, first run", "in memory, rerun",
              "on disk, first run", "on disk, rerun after one check"]
    print(markdown_table(header, [rules_row(n) for n in sizes]))

    kb = scene(baseline)
    run_rules(kb)
    t = time.perf_counter()
    ours = run_rules(kb)
    ours_s = time.perf_counter() - t
    t = time.perf_counter()
    theirs = run_rules_pyshacl(kb.data_graph(), onto)
    theirs_s = time.perf_counter() - t
    same = set(theirs) == inferred(kb)
    print(f"\npySHACL SHACL-AF on {baseline} buildings: {theirs_s:.1f} s, SSS on Oxigraph {ours_s:.3f} s: "
          f"{theirs_s / ours_s:.0f} x; the same {ours.facts} facts and {ours.provenance} provenance triples: "
          f"{'yes' if same else 'NO'}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--buildings", default="1000,10000", help="scene sizes, comma-separated")
    ap.add_argument("--baseline", type=int, default=24, help="buildings for the pySHACL rules run")
    ap.add_argument("--skip", nargs="*", default=[], choices=["rules", "shapes"])
    args = ap.parse_args(argv)
    sizes = [int(s) for s in args.buildings.split(",")]
    onto = merged_graph()
    if "rules" not in args.skip:
        rules_tables(sizes, args.baseline, onto)
    if "shapes" not in args.skip:
        print("\nSHACL validation of the asserted and inferred facts (seconds):")
        header = ["buildings", "triples", "violations", "SSS: SPARQL on Oxigraph", "pySHACL with RDFS inference",
                  "ratio", "same focus nodes and paths"]
        print(markdown_table(header, [shapes_row(n, onto) for n in sizes]))


if __name__ == "__main__":
    main()

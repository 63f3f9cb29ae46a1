"""`sss demo`: the main job on the built-in scene, from a point cloud to a command post's answers.

A synthetic scan of a disaster site is made on the spot (two scanner stations
of a UGV), extracted with the paper's pipeline, ingested as OWL individuals,
and reasoned over: the rules, the SHACL shapes, the RCC8 network and HermiT.
The command post states what no scan can tell (the disaster time, the fleet);
a team then reports a building checked, the rules run again, and the answers
change. Use, levels and damage of a building are never guessed.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from .results import table
from .store import KnowledgeBase
from .vocab import DATA, INFERRED_GRAPH, INGEST_GRAPH_BASE, SPARQL_PREFIXES

COMMAND_POST_GRAPH = INGEST_GRAPH_BASE + "command-post"
UGV, SCANNER, UAV = str(DATA["ugv-1"]), str(DATA["ugv-1-scanner"]), str(DATA["uav-1"])
SCAN_TIME = "2026-12-13T12:05:00Z"

# what the command post states: the scenario and the fleet (a scan sees neither)
COMMAND_POST = f"""
@prefix sss: <https://w3id.org/sss/ontology#> .
@prefix data: <https://w3id.org/sss/data/> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix xsd: <http://www.w3.org/2001/XMLSchema#> .
data:scenario a sss:Scenario ; rdfs:label "earthquake, 11:40 local time" ; sss:disasterTime sss:Daytime .
<{UGV}> a sss:UGV ; rdfs:label "tracked UGV" ; sss:maxSlope "18.0"^^xsd:double ;
    sss:carriesScanner <{SCANNER}> ; sss:hasFootprint data:ugv-1-footprint ; sss:robotHeight "0.5"^^xsd:double .
data:ugv-1-footprint a sss:Footprint ; sss:footprintLength "0.8"^^xsd:double ; sss:footprintWidth "0.6"^^xsd:double .
<{SCANNER}> a sss:LaserScanner ; rdfs:label "terrestrial laser scanner on the UGV" ;
    sss:maxLaserRange "187.0"^^xsd:double .
<{UAV}> a sss:UAV ; rdfs:label "quadcopter UAV" ; sss:hasFootprint data:uav-1-footprint ;
    sss:robotHeight "1.0"^^xsd:double .
data:uav-1-footprint a sss:Footprint ; sss:footprintLength "1.0"^^xsd:double ; sss:footprintWidth "1.0"^^xsd:double .
"""

BUILDINGS = """
SELECT ?building ?damage ?probability ?checked ?d2 WHERE {
  ?b a sss:Building ; sss:extractedFrom ?scan ; sss:hasCentroid [ sss:x ?x ; sss:y ?y ] .
  ?scan sss:stationPose [ sss:x ?sx ; sss:y ?sy ] .
  FILTER NOT EXISTS { ?scan sss:stationPose [ sss:x ?ox ] FILTER (?ox < ?sx) }   # the first station
  OPTIONAL { ?b sss:hasDamageLevel/rdfs:label ?d }
  OPTIONAL { ?b sss:victimProbability ?p . ?p rdfs:label ?pl ; sss:victimProbabilityRank ?rank }
  OPTIONAL { ?b sss:isChecked ?c }
  BIND (COALESCE(?d, "not estimated") AS ?damage)
  BIND (COALESCE(?pl, "none") AS ?probability)
  BIND (COALESCE(?c, false) AS ?checked)
  BIND ((?x - ?sx) * (?x - ?sx) + (?y - ?sy) * (?y - ?sy) AS ?d2)
  BIND (STRAFTER(STR(?b), STR(data:)) AS ?building)
} ORDER BY DESC(COALESCE(?rank, -1)) ?d2"""

QUESTIONS: list[tuple[str, str]] = [
    ("Which buildings have not been checked yet, highest victim probability first, nearest the UGV first?", """
SELECT ?building ?probability ?damage ?d2 WHERE {
  ?b a sss:Building ; sss:victimProbability ?p ; sss:hasCentroid [ sss:x ?x ; sss:y ?y ] ; sss:extractedFrom ?scan .
  FILTER NOT EXISTS { ?b sss:isChecked true }
  ?p rdfs:label ?probability ; sss:victimProbabilityRank ?rank .
  ?scan sss:stationPose [ sss:x ?sx ; sss:y ?sy ] .
  FILTER NOT EXISTS { ?scan sss:stationPose [ sss:x ?ox ] FILTER (?ox < ?sx) }
  OPTIONAL { ?b sss:hasDamageLevel/rdfs:label ?d }
  BIND (COALESCE(?d, "not estimated") AS ?damage)
  BIND ((?x - ?sx) * (?x - ?sx) + (?y - ?sy) * (?y - ?sy) AS ?d2)
  BIND (STRAFTER(STR(?b), STR(data:)) AS ?building)
} ORDER BY DESC(?rank) ?d2"""),
    ("Which space cells around the UAV need attention?", f"""
SELECT ?cell ?relation ?status ?attention WHERE {{
  <{UAV}> ?rel ?c .
  VALUES ?rel {{ sss:EC sss:PO sss:TPP sss:NTPP }}
  ?c a sss:SpaceCell ; sss:hasSpaceStatus ?s . ?s rdfs:label ?status .
  ?rel skos:altLabel ?relation .
  BIND (IF(?s IN (sss:AttentionNeeded, sss:Dangerous, sss:Unknown), "yes", "no") AS ?attention)
  BIND (REPLACE(STR(?c), "^.*/", "") AS ?cell)
}} ORDER BY DESC(?attention) ?cell"""),
    ("Where may the UGV drive, by the passability rule?", """
SELECT ?class (COUNT(?o) AS ?objects) ?passable WHERE {
  ?o sss:ugvPassable ?passable ; a ?k . ?k rdfs:subClassOf sss:RealSpatialConcept .
  FILTER (?k IN (sss:Ground, sss:Building, sss:Vegetation, sss:OtherObject))
  BIND (REPLACE(STR(?k), "^.*#", "") AS ?class)
} GROUP BY ?class ?passable ORDER BY DESC(?passable) ?class"""),
]


def _rows(kb: KnowledgeBase, sparql: str) -> tuple[list[str], list[list]]:
    from .demo import answer

    variables, rows = answer(kb, sparql)
    if "d2" in variables:   # SPARQL 1.1 has no square root: the distance is taken here, for reading
        k = variables.index("d2")
        variables = variables[:k] + ["distance_m"] + variables[k + 1:]
        rows = [r[:k] + [f"{math.sqrt(float(r[k].value)):.0f}"] + r[k + 1:] for r in rows]
    return variables, rows


def uav_box(model) -> tuple[list[float], list[float]]:
    """A 1 m box for the UAV, hovering at the lowest corner of the first cell that needs attention.

    Parameters
    ----------
    model : SemanticModel

    Returns
    -------
    bbox_min, bbox_max : list of float
        The box is centred on a corner of the grid, so the UAV is on the verge of up to eight cells,
        as in the paper's Fig. 8; over the middle of the site when no cell needs attention.

    Examples
    --------
    >>> from extractors.model import SemanticModel, SpaceCell
    >>> cell = SpaceCell(index=[1, 2, 0], bbox_min=[10, 20, 0], bbox_max=[20, 30, 10], status="attention_needed",
    ...                  points=40, fill=0.01)
    >>> uav_box(SemanticModel(source="scan", space_cells=[cell]))
    ([9.5, 19.5, 9.5], [10.5, 20.5, 10.5])
    """
    flagged = [c for c in model.space_cells if c.status == "attention_needed"]
    if flagged:
        corner = list(flagged[0].bbox_min)
        corner[2] = flagged[0].bbox_max[2]
    else:
        lo = [min(c.bbox_min[i] for c in model.space_cells) for i in range(3)]
        hi = [max(c.bbox_max[i] for c in model.space_cells) for i in range(3)]
        corner = [(a + b) / 2 for a, b in zip(lo, hi, strict=True)]
    return [v - 0.5 for v in corner], [v + 0.5 for v in corner]


def run_site_demo(kb: KnowledgeBase, *, seed: int = 0, size: float = 90.0, points: int = 200_000,
                  check: bool = True, out: Callable[[str], None] = print) -> dict:
    """Scan, extract, ingest, reason and answer; `sss demo`.

    Parameters
    ----------
    kb : KnowledgeBase
        Where the scan and the command post's facts go (the scan's graph is replaced when it is there).
    seed, size, points : optional
        The synthetic site: its seed, its edge in metres and the points of the scan.
    check : bool, optional
        Also check the ontology and the data with HermiT (Java; the slowest step).
    out : callable, optional
        Where each line goes.

    Returns
    -------
    result : dict
        ``counts`` (objects per class, cells per status), ``individuals`` (per SSS class), ``buildings``
        (the table before and after the check), ``answers`` (each question's variables and rows),
        ``violations``, ``rcc8_consistent``, ``consistent`` (with ``check``) and ``seconds`` per step.
    """
    started = time.perf_counter()
    result: dict = {"seconds": {}}
    out(f"SSS demo: knowledge base {'in ' + str(kb.path) if kb.path else 'in memory'}")
    _scan_to_knowledge(kb, seed, size, points, result, out)
    _reason(kb, check, result, out)
    _team_check(kb, result, out)
    answers = {}
    for k, (question, sparql) in enumerate(QUESTIONS, 1):
        variables, rows = _rows(kb, sparql)
        answers[question] = (variables, rows)
        out("")
        out(f"Q{k}. {question}")
        out(table(variables, rows) if rows else "  (no answer)")
    result["answers"] = answers
    out("")
    out(f"{len(kb)} quads in {len(kb.graphs())} graphs ({kb.graph_size(INFERRED_GRAPH)} inferred facts); "
        + ", ".join(f"{k} {v:.1f} s" for k, v in result["seconds"].items())
        + f"; total {time.perf_counter() - started:.1f} s")
    return result


def _timed(result: dict, name: str, fn, *args, **kwargs):
    t = time.perf_counter()
    value = fn(*args, **kwargs)
    result["seconds"][name] = time.perf_counter() - t
    return value


def _scan_to_knowledge(kb, seed, size, points, result, out) -> None:
    """Steps 1 to 3: scan, extract, ingest with the command post's facts."""
    from extractors.extract import extract
    from extractors.synthetic.scanner import synthetic_scan

    from .ingest import ingest_model
    from .spatial_relations import Robot

    scan = _timed(result, "scan", synthetic_scan, points=points, seed=seed, size=size, scanners=2)
    out(f"  1. scan: a synthetic {size:g} x {size:g} m disaster site (seed {seed}), {len(scan.cloud)} points "
        f"from 2 stations of {UGV.rsplit('/', 1)[-1]}")
    model = _timed(result, "extract", extract, scan.cloud).model
    counts = result["counts"] = model.counts()
    out("  2. extract: " + ", ".join(f"{k} {v}" for k, v in counts["objects"].items()) + " | space cells "
        + ", ".join(f"{k} {v}" for k, v in counts["space_cells"].items()))

    def ingest():
        kb.ensure_ontology()
        report = ingest_model(kb, model, time=SCAN_TIME, robot=UGV, scanner=SCANNER,
                              robots=(Robot(UAV, *(tuple(v) for v in uav_box(model))),))
        kb.load_data(COMMAND_POST.encode(), "ttl", graph=COMMAND_POST_GRAPH, name="the command post's facts",
                     replace=True)
        return report

    report = _timed(result, "ingest", ingest)
    result["individuals"] = dict(report.classes)
    out(f"  3. ingest: {report.triples} triples in <{report.graph}>, {report.classes['Building']} buildings on "
        f"the site; the command post states the disaster time "
        f"(daytime) and the fleet")


def _reason(kb, check: bool, result, out) -> None:
    """Steps 4 to 6: the rules, the SHACL shapes, the RCC8 network and (with ``check``) HermiT."""
    from .consistency import check_rcc8
    from .rules import run_rules, validate_store

    inferred = _timed(result, "rules", run_rules, kb)
    out("  4. rules: " + ", ".join(f"{r.label} {r.facts}" for r in inferred.rules) + " facts")
    violations = _timed(result, "validate", validate_store, kb.store)
    result["violations"] = [str(v) for v in violations]
    out(f"  5. SHACL shapes: {'the data conforms' if not violations else f'{len(violations)} violation(s)'}")
    for v in violations[:5]:
        out(f"       {v}")
    rcc8 = _timed(result, "rcc8", check_rcc8, kb, implied_dc=True)
    result["rcc8_consistent"] = rcc8.consistent
    line = (f"  6. consistency: RCC8 network of {rcc8.facts} relations, DC implied elsewhere: "
            + ("consistent" if rcc8.consistent else "INCONSISTENT (run sss consistency)"))
    if check:
        from .ontology import check_ontology

        owl = _timed(result, "hermit", check_ontology, kb.data_graph(include_inferred=True), profile=False)
        result["consistent"] = owl.consistent
        line += "; HermiT on ontology + data: " + ("consistent" if owl.consistent else "INCONSISTENT")
    out(line)


def _team_check(kb, result, out) -> None:
    """A team reports the nearest unchecked building checked; the rules run again."""
    from .rules import run_rules

    before = _rows(kb, BUILDINGS)
    out("")
    out("Buildings by damage and victim probability (damage: estimated from the scan's geometry; use: "
        "unknown until someone states it):")
    out(table(*before))
    nearest = next((r[0] for r in before[1] if r[3].value == "false"), None)
    if nearest is not None:
        kb.update(SPARQL_PREFIXES + f"""INSERT DATA {{ GRAPH <{COMMAND_POST_GRAPH}> {{
            <{DATA}{nearest.value}> sss:isChecked true ; sss:checkedAt "2026-12-13T13:30:00Z"^^xsd:dateTime
        }} }}""")
        again = _timed(result, "recheck", run_rules, kb)
        out("")
        out(f"A team reports {nearest.value} checked; the rules run again ({again.facts} facts, "
            f"{again.seconds:.2f} s): its victim probability is now "
            + next(r[2].value for r in _rows(kb, BUILDINGS)[1] if r[0].value == nearest.value))
    result["buildings"] = (before, _rows(kb, BUILDINGS))


__all__ = ["COMMAND_POST", "QUESTIONS", "run_site_demo", "uav_box"]

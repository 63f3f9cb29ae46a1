"""`sss demo`: the ontology plus a small example scene, and a command post's first questions.

The example scene (``ontology/examples/demo-scene.ttl``) holds buildings of
different use and damage, a cable, a victim and its worksite, a UGV, a UAV
and a few space cells, each with its bounding box. The RCC8 relations between
them are computed from the boxes, not written by hand.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pyoxigraph as ox
import rdflib

from .ontology import ontology_dir
from .results import solutions_rows, table
from .spatial_relations import rcc8_triples_from_boxes
from .store import KnowledgeBase
from .vocab import DATA, INGEST_GRAPH_BASE, SPARQL_PREFIXES

DEMO_GRAPH = INGEST_GRAPH_BASE + "demo-scene"

QUESTIONS: list[tuple[str, str]] = [
    ("Which buildings are there, how badly damaged, and has a team checked them?", """
SELECT ?building ?use ?levels ?damage ?checked WHERE {
  ?b a ?type ; rdfs:label ?building ; sss:hasDamageLevel ?d ; sss:isChecked ?checked .
  ?type rdfs:subClassOf* sss:Building ; rdfs:label ?use .
  FILTER NOT EXISTS { ?sub rdfs:subClassOf ?type . ?b a ?sub . FILTER(?sub != ?type) }
  ?d rdfs:label ?damage ; sss:damageRank ?rank .
  OPTIONAL { ?b sss:buildingLevels ?levels }
} ORDER BY DESC(?rank) ?building"""),
    ("Which unchecked buildings are damaged worse than medium (the victim rule's first two questions)?", """
SELECT ?building ?damage ?material WHERE {
  ?b a/rdfs:subClassOf* sss:Building ; rdfs:label ?building ; sss:isChecked false ;
     sss:hasDamageLevel ?d .
  ?d sss:damageRank ?rank ; rdfs:label ?damage .
  sss:MediumDamage sss:damageRank ?medium .
  FILTER(?rank > ?medium)
  OPTIONAL { ?b sss:buildingMaterial/rdfs:label ?material }
} ORDER BY DESC(?rank)"""),
    ("Which space cells does the UAV occupy, and what is their status?", """
SELECT ?cell ?relation ?status WHERE {
  data:uav-1 ?rel ?c .
  VALUES ?rel { sss:PO sss:TPP sss:NTPP sss:EQ sss:EC }
  ?c a sss:SpaceCell ; rdfs:label ?cell ; sss:hasSpaceStatus/rdfs:label ?status .
  ?rel skos:altLabel ?relation .
} ORDER BY ?status ?cell"""),
    ("What touches the apartment block (building-1)?", """
SELECT ?thing ?kind WHERE {
  data:building-1 sss:EC ?t .
  ?t rdfs:label ?thing ; a ?k . ?k rdfs:label ?kind .
  FILTER(?k != owl:NamedIndividual)
  FILTER NOT EXISTS { ?t a ?sub . ?sub rdfs:subClassOf ?k . FILTER(?sub != ?k) }
} ORDER BY ?kind ?thing"""),
    ("Where are the victims, and which worksite covers them?", """
SELECT ?victim ?building ?worksite ?triage ?asr WHERE {
  ?v a/rdfs:subClassOf* sss:Victim ; rdfs:label ?victim ; sss:victimLocatedIn ?b .
  ?b rdfs:label ?building .
  ?v ?inside ?b . VALUES ?inside { sss:NTPP sss:TPP }
  OPTIONAL {
    ?w sss:worksiteStructure ?b ; sss:worksiteId ?worksite .
    ?b ?partOf ?w . VALUES ?partOf { sss:NTPP sss:TPP sss:EQ }
    OPTIONAL { ?w sss:hasTriageCategory/rdfs:label ?triage }
    OPTIONAL { ?w sss:hasASRLevel/rdfs:label ?asr }
  }
}"""),
    ("Which robots are deployed, and what limits them?", """
SELECT ?robot ?kind ?maxSlopeDeg ?footprint ?laserRangeM WHERE {
  ?r a ?k ; rdfs:label ?robot . ?k rdfs:subClassOf sss:Robot ; rdfs:label ?kind .
  OPTIONAL { ?r sss:maxSlope ?maxSlopeDeg }
  OPTIONAL { ?r sss:hasFootprint [ sss:footprintLength ?l ; sss:footprintWidth ?w ]
             BIND(CONCAT(STR(?l), " x ", STR(?w), " m") AS ?footprint) }
  OPTIONAL { ?r sss:maxLaserRange ?laserRangeM }
} ORDER BY ?robot"""),
]


def demo_scene_path() -> Path:
    """The installed ``ontology/examples/demo-scene.ttl``."""
    return ontology_dir() / "examples" / "demo-scene.ttl"


def load_demo_scene(kb: KnowledgeBase, *, eps: float = 0.01):
    """Load the ontology and the example scene with its RCC8 relations, in one ingest.

    Parameters
    ----------
    kb : KnowledgeBase
        Where to load it; the scene's graph is replaced when it is there already.
    eps : float, optional
        Bounds this close, in metres, are equal when the relations are computed.

    Returns
    -------
    result : IngestResult
    triples : int
        How many RCC8 triples were computed (each relation is stored both ways).

    Examples
    --------
    >>> kb = KnowledgeBase()
    >>> result, relations = load_demo_scene(kb)
    >>> answer(kb, "SELECT (COUNT(?r) AS ?n) WHERE { ?r a sss:UAV }")[1][0][0].value
    '1'
    """
    kb.ensure_ontology()
    scene = demo_scene_path()
    quads = kb.parse_file(scene)
    relations = rcc8_triples_from_boxes(rdflib.Graph().parse(scene, format="turtle"), eps=eps)
    quads += [ox.Quad(ox.NamedNode(s), ox.NamedNode(p), ox.NamedNode(o)) for s, p, o in relations]
    result = kb.ingest_quads(quads, source=scene.resolve().as_uri(), graph=DEMO_GRAPH,
                             robot=str(DATA["ugv-1"]), scanner=str(DATA["scanner-1"]), replace=True)
    return result, len(relations)


def answer(kb: KnowledgeBase, sparql: str) -> tuple[list[str], list[list]]:
    """The variables and rows of a SELECT query, the SSS prefixes declared."""
    return solutions_rows(kb.query(SPARQL_PREFIXES + sparql))


def run_demo(kb: KnowledgeBase, *, check: bool = True, out: Callable[[str], None] = print) -> dict:
    """Load the example scene and print the answers to :data:`QUESTIONS`; `sss demo`.

    Parameters
    ----------
    kb : KnowledgeBase
    check : bool, optional
        Also check the ontology and the scene with HermiT (Java).
    out : callable, optional
        Where each line goes.

    Returns
    -------
    answers : dict
        Each question's (variables, rows), and the verdicts ``rcc8_consistent`` and (with ``check``) ``consistent``.
    """
    result, n_rel = load_demo_scene(kb)
    out(f"SSS demo: knowledge base {'in ' + str(kb.path) if kb.path else 'in memory'}")
    out(f"  ontology version <{kb.ontology_version()}>")
    out(f"  example scene: {result.triples} triples, {n_rel // 2} RCC8 relations computed from bounding boxes "
        f"(stored both ways; DC implied elsewhere), graph <{result.graph}>")
    out(f"  store: {len(kb)} quads in {len(kb.graphs())} named graphs")
    answers = {}
    for k, (question, sparql) in enumerate(QUESTIONS, 1):
        variables, rows = answer(kb, sparql)
        answers[question] = (variables, rows)
        out("")
        out(f"Q{k}. {question}")
        out(table(variables, rows) if rows else "  (no answer)")
    from .consistency import check_rcc8

    rcc8 = check_rcc8(kb, implied_dc=True)
    out("")
    out(f"RCC8 network over {rcc8.facts} stored relations, DC implied elsewhere: "
        + ("consistent" if rcc8.consistent else f"INCONSISTENT ({len(rcc8.conflicts)} conflicts; run sss consistency)"))
    answers["rcc8_consistent"] = rcc8.consistent
    if check:
        from .ontology import check_ontology

        report = check_ontology(kb.data_graph(), profile=False)
        out("")
        out("HermiT (owlready2) on ontology + scene: " + ("consistent" if report.consistent else "INCONSISTENT"))
        for f in report.findings:
            out(f"  - {f}")
        answers["consistent"] = report.consistent
    return answers

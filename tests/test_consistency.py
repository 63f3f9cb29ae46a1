"""RCC8 relations of a semantic model in the knowledge base, and `sss consistency` over them."""

import json

import numpy as np
import pytest
from conftest import run_sss

from extractors.model import SemanticModel, SemanticObject, SpaceCell
from sss_kb.consistency import check_consistency, check_rcc8
from sss_kb.demo import load_demo_scene
from sss_kb.qstrr import calculus as cal
from sss_kb.qstrr.network import Network
from sss_kb.qstrr.relations import CONVERSE_NAMES, NAMES
from sss_kb.spatial_relations import (
    Robot,
    model_regions,
    model_relations,
    region_relations,
    relation_triples,
    relations_network,
)
from sss_kb.store import KnowledgeBase
from sss_kb.vocab import DATA, SPARQL_PREFIXES

KINDS = ("object", "cell", "robot")

D = str(DATA)


def small_model() -> SemanticModel:
    def obj(i, cls, lo, hi):
        return SemanticObject(i, cls, lo, hi, 100, [(a + b) / 2 for a, b in zip(lo, hi, strict=True)])

    def cell(ijk, status):
        return SpaceCell(list(ijk), [10.0 * k for k in ijk], [10.0 * k + 10 for k in ijk],
                         status, 0 if status == "free" else 500, 0.1)

    return SemanticModel(
        source="test",
        objects=[obj(0, "ground", [0, 0, -1], [20, 10, 0]),
                 obj(1, "building", [2, 2, 0], [8, 8, 6]),        # inside cell (0,0,0), standing on the ground
                 obj(2, "vegetation", [12, 3, 0], [14, 5, 12]),   # a tree reaching into cell (1,0,1)
                 obj(3, "other", [3, 3, 0], [4, 4, 1])],           # a car-sized block inside the building's box
        space_cells=[cell((0, 0, 0), "dangerous"), cell((1, 0, 0), "dangerous"), cell((1, 0, 1), "attention_needed"),
                     cell((0, 0, 1), "free")])


def test_model_relations_between_objects_cells_and_robots():
    ugv = Robot(D + "ugv-1", (9, 4, 0), (10, 5, 0.6))        # against the face between cells (0,0,0) and (1,0,0)
    rel = {(s, o): r for s, r, o in model_relations(small_model(), robots=[ugv])}
    assert rel[(D + "object-1", D + "cell-0-0-0")] == "TPP"      # its floor is the cell's floor
    assert rel[(D + "object-0", D + "object-1")] == "EC"       # the building stands on the ground
    assert rel[(D + "object-1", D + "object-3")] == "TPPi"
    assert rel[(D + "object-2", D + "cell-1-0-1")] == "PO"

    def of(x, y):
        return rel.get((x, y)) or CONVERSE_NAMES.get(rel.get((y, x)), "DC")

    assert of(D + "ugv-1", D + "cell-0-0-0") == "TPP"
    assert of(D + "ugv-1", D + "cell-1-0-0") == "EC"
    assert of(D + "ugv-1", D + "object-1") == "DC" and (D + "ugv-1", D + "object-1") not in rel
    assert not any("cell" in s and "cell" in o for s, o in rel), "cells are not related to cells by default"


@pytest.mark.slow
def test_model_relations_are_consistent_in_the_knowledge_base(small_extraction):
    """On a real extraction: the whole network (DC where nothing is stored) is closed as computed,
    and the relations asserted both ways in a knowledge base pass the check."""
    model = small_extraction.model
    robots = [Robot(f"{D}scanner-{k}", tuple(o), tuple(x + 0.5 for x in o))
              for k, o in enumerate(model.scanner_origins)]
    regions = model_regions(model, robots=robots)
    rels = model_relations(model, robots=robots)
    assert len(rels) > len(model.objects)
    every_pair = [(a, b) for a in KINDS for b in KINDS]
    net = relations_network(regions, region_relations(regions, pairs=every_pair), implied_dc=True)
    closed, again = net.closure()
    assert closed and (again.matrix == net.matrix).all()
    kb = KnowledgeBase()
    kb.update("INSERT DATA { " + " ".join(f"<{s}> <{p}> <{o}> ." for s, p, o in relation_triples(rels)) + " }")
    report = check_rcc8(kb)
    assert report.consistent and report.facts == len(rels)


@pytest.fixture
def demo_kb_fresh():
    kb = KnowledgeBase()
    load_demo_scene(kb)
    return kb


def test_demo_scene_is_consistent_both_ways(demo_kb_fresh):
    report = check_consistency(demo_kb_fresh, hermit=False)
    assert report.ok and report.rcc8.facts > 30 and report.rcc8.by_hand == 0
    assert check_rcc8(demo_kb_fresh, implied_dc=True).consistent


CONFLICT = SPARQL_PREFIXES + """INSERT DATA {
  data:area-a a sss:SpatialConcept .
  data:building-2 sss:DC data:area-a .
  data:victim-1 sss:TPP data:area-a .
}"""


@pytest.mark.slow
def test_a_conflict_added_by_hand_is_named_with_its_facts(demo_kb_fresh):
    """The issue's example: V NTPP B (computed), B DC A and V TPP A (by hand); HermiT sees nothing wrong."""
    demo_kb_fresh.update(CONFLICT)
    report = check_consistency(demo_kb_fresh)
    assert not report.ok and report.hermit_consistent is True
    (conflict,) = report.rcc8.conflicts
    assert set(conflict.individuals) == {D + "victim-1", D + "building-2", D + "area-a"}
    stated = {(f.subject, tuple(cal.relation_names(f.relation)), f.object) for f in conflict.facts}
    assert stated == {(D + "victim-1", ("NTPP",), D + "building-2"), (D + "building-2", ("DC",), D + "area-a"),
                      (D + "victim-1", ("TPP",), D + "area-a")}
    assert "leave only" in conflict.reason and report.rcc8.by_hand == 2
    text = report.text()
    assert "INCONSISTENT: 1 conflict" in text and "default graph" in text and "result: CONFLICTS" in text


def test_implied_dc_turns_a_missing_relation_into_a_conflict(demo_kb_fresh):
    # The UAV flies 10 m up, above the worksite's 5 m box: they are DC, so no relation is stored.
    # Saying the UAV is inside the worksite contradicts nothing stated, but with implied DC it does.
    demo_kb_fresh.update(SPARQL_PREFIXES + "INSERT DATA { data:uav-1 sss:NTPP data:worksite-c1 . }")
    assert check_rcc8(demo_kb_fresh).consistent
    report = check_rcc8(demo_kb_fresh, implied_dc=True)
    assert not report.consistent
    assert any(f.implied for c in report.conflicts for f in c.facts)


@pytest.mark.slow
def test_owl_clash_goes_to_hermit_and_to_the_rcc8_check(demo_kb_fresh):
    demo_kb_fresh.update(SPARQL_PREFIXES
                         + "INSERT DATA { data:car-1 sss:PO data:tree-1 . data:car-1 sss:EC data:tree-1 . }")
    report = check_consistency(demo_kb_fresh)
    assert report.hermit_consistent is False and not report.rcc8.consistent
    (conflict,) = report.rcc8.conflicts
    assert set(conflict.individuals) == {D + "car-1", D + "tree-1"}


@pytest.mark.e2e
@pytest.mark.slow
def test_consistency_command(tmp_path):
    data = tmp_path / "kb"
    assert run_sss("demo", "--example", "--no-check", data=data).returncode == 0
    p = run_sss("consistency", "--no-hermit", data=data, in_process=True)
    assert p.returncode == 0 and "consistent" in p.stdout and "result: OK" in p.stdout
    assert run_sss("update", "--prefixes", CONFLICT[len(SPARQL_PREFIXES):], data=data, in_process=True).returncode == 0
    p = run_sss("consistency", data=data)
    assert p.returncode == 1
    assert "data:victim-1 TPP data:area-a" in p.stdout
    assert "HermiT (owlready2) on ontology + data: consistent" in p.stdout
    doc = json.loads(run_sss("consistency", "--no-hermit", "--json", data=data, in_process=True).stdout)
    assert doc["ok"] is False and len(doc["rcc8"]["conflicts"]) == 1


@pytest.mark.e2e
@pytest.mark.slow
def test_rcc8_relate_command_writes_rdf_and_a_csp_network(tmp_path):
    model = tmp_path / "model.json"
    small_model().to_json(model)
    ttl, csp = tmp_path / "rel.ttl", tmp_path / "rel.csp"
    p = run_sss("rcc8", "relate", str(model), "--out", str(ttl),
                "--robot", D + "ugv-1", "9", "4", "0", "10", "5", "0.6")
    assert p.returncode == 0, p.stderr
    assert "robot TPP cell: 1" in p.stdout and "object TPP cell" in p.stdout
    n_rel = int(p.stdout.split("), ")[1].split(" relations")[0])
    import rdflib

    g = rdflib.Graph().parse(ttl)
    assert len(g) == 2 * n_rel
    p = run_sss("rcc8", "relate", str(model), "--out", str(csp))
    assert p.returncode == 0, p.stderr
    from sss_kb.qstrr.network import read_csp

    (net,) = read_csp(csp)
    nodes = (tmp_path / "rel.nodes.txt").read_text().split("\n")
    assert net.n == 8 and nodes[1] == "1 " + D + "object-1"
    assert (net.matrix != cal.UNIVERSAL).all() and net.solve()[0]     # DC written for unrelated pairs
    assert run_sss("rcc8", "check", str(csp)).stdout.strip() == "#model: 1"
    bad = run_sss("rcc8", "relate", str(model), "--out", str(tmp_path / "rel.xyz"))
    assert bad.returncode == 1 and "use .csp or one of" in bad.stderr


def test_implied_dc_check_by_groups_agrees_with_the_whole_network(monkeypatch):
    """Deciding each group of stated facts alone (regions DC to the rest placed far away) gives the
    same verdict as the whole network with every implied DC, on random small knowledge bases."""
    import sss_kb.consistency as consistency

    rng = np.random.default_rng(5)
    names = [f"{D}r{k}" for k in range(9)]
    verdicts = set()
    for trial in range(40):
        kb = KnowledgeBase()
        boxed = [x for x in names if rng.random() < 0.7]
        stated = {}
        for _ in range(int(rng.integers(2, 9))):
            a, b = rng.choice(len(names), 2, replace=False)
            stated[(names[a], names[b])] = NAMES[int(rng.integers(0, 8))]
        triples = [f"<{x}> sss:hasBoundingBox <{x}-box> ." for x in boxed]
        triples += [f"<{a}> sss:{r} <{b}> ." for (a, b), r in stated.items()]
        kb.update(SPARQL_PREFIXES + "INSERT DATA { " + " ".join(triples) + " }")
        got = check_rcc8(kb, implied_dc=True).consistent
        # the whole network: every node, DC between boxed pairs with nothing stored
        idx = {x: k for k, x in enumerate(names)}
        net = Network.universal(len(names))
        pairs = {frozenset(p) for p in stated}
        for i, a in enumerate(boxed):
            for b in boxed[i + 1:]:
                if frozenset((a, b)) not in pairs:
                    net.constrain(idx[a], idx[b], cal.BASE[cal.DC])
        for (a, b), r in stated.items():
            net.constrain(idx[a], idx[b], cal.BASE[NAMES.index(r)])
        assert got == net.solve()[0], f"trial {trial}"
        verdicts.add(got)
    assert verdicts == {True, False}
    monkeypatch.setattr(consistency, "MAX_IMPLIED_DC", 3)
    with pytest.raises(ValueError, match="implied DC over .* individuals with bounding boxes is too large"):
        check_rcc8(kb, implied_dc=True)


def test_two_space_cells_are_never_implied_dc():
    """Cell-to-cell relations are the grid's and not stored: an object in one cell touching the next is fine."""
    from sss_kb.qstrr.calculus import BASE, EC, TPP
    from sss_kb.qstrr.conflicts import Fact, find_conflicts

    stated = (("stated", "g"),)
    facts = [Fact("object", BASE[EC], "cell-1", stated), Fact("object", BASE[TPP], "cell-2", stated)]
    boxed = {"object", "cell-1", "cell-2"}
    assert not find_conflicts(facts, boxed=boxed, implied_dc=True).consistent
    assert find_conflicts(facts, boxed=boxed, implied_dc=True, grid={"cell-1", "cell-2"}).consistent


def test_implied_dc_in_the_knowledge_base_spares_neighbouring_cells(kb):
    from sss_kb.consistency import check_rcc8
    from sss_kb.vocab import SPARQL_PREFIXES

    boxes = "".join(f"""data:{name} sss:hasBoundingBox [ a sss:BoundingBox ; sss:minX {x0}e0 ; sss:minY 0e0 ;
        sss:minZ 0e0 ; sss:maxX {x1}e0 ; sss:maxY 10e0 ; sss:maxZ 10e0 ] .
""" for name, x0, x1 in (("c1", 0, 10), ("c2", 10, 20), ("car", 10, 14)))
    kb.update(SPARQL_PREFIXES + f"""INSERT DATA {{ data:c1 a sss:SpaceCell . data:c2 a sss:SpaceCell .
        data:car a sss:OtherObject ; sss:EC data:c1 ; sss:TPP data:c2 . {boxes} }}""")
    assert check_rcc8(kb, implied_dc=True).consistent
    kb.update(SPARQL_PREFIXES + "DELETE DATA { data:c2 a sss:SpaceCell }")   # no longer two cells: DC implied
    assert not check_rcc8(kb, implied_dc=True).consistent

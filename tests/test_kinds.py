"""Object kinds: trees and bushes, vehicles, poles, cables and debris heaps named from their boxes."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from extractors.evaluation.accuracy import kind_scores
from extractors.kinds import KINDS, ground_clearance, object_kinds
from extractors.model import SemanticModel, SemanticObject
from extractors.params import ExtractParams, KindParams

ALLOWED = {2: {"ground"}, 6: {"building", "debris heap"}, 5: {"tree", "bush"},
           1: {"vehicle", "pole", "cable", "other"}}


@settings(max_examples=100, deadline=None)
@given(st.integers(1, 40).flatmap(lambda m: st.tuples(
    arrays(np.int64, m, elements=st.sampled_from([1, 2, 5, 6])),
    arrays(np.float64, (m, 3), elements=st.floats(0.0, 30.0)),
    arrays(np.float64, m, elements=st.floats(-1.0, 10.0)),
    arrays(np.bool_, m))))
def test_a_kind_never_contradicts_the_area_class(case):
    cls, half, clearance, collapsed = case
    lo = np.zeros((len(cls), 3))
    kinds = object_kinds(cls, half, lo, 2 * half, collapsed, clearance=clearance)
    assert all(k in KINDS for k in kinds)
    for c, k in zip(cls, kinds, strict=True):
        assert k in ALLOWED[int(c)]


def test_sizes_and_clearance_decide():
    car = np.array([[2.2, 0.9, 0.75]])           # 4.4 x 1.8 x 1.5 m
    lo, hi = np.zeros((1, 3)), 2 * car
    assert object_kinds([1], car, lo, hi, clearance=[0.1]).tolist() == ["vehicle"]
    assert object_kinds([1], car, lo, hi, clearance=[4.0]).tolist() == ["other"]      # not on the ground
    line = np.array([[5.0, 0.02, 0.15]])
    assert object_kinds([1], line, np.zeros((1, 3)), 2 * line, clearance=[6.0]).tolist() == ["cable"]
    assert object_kinds([1], line, np.zeros((1, 3)), 2 * line, clearance=[0.0]).tolist() == ["other"]
    crown = np.array([[3.0, 3.0, 2.0]])
    assert object_kinds([5], crown, np.zeros((1, 3)), 2 * crown).tolist() == ["tree"]   # 4 m tall
    low = KindParams(tree_min_height=5.0)
    assert object_kinds([5], crown, np.zeros((1, 3)), 2 * crown, params=low).tolist() == ["bush"]


def test_ground_clearance_reads_the_ground_under_the_object():
    rng = np.random.default_rng(1)
    xy = rng.uniform(0, 40, (4000, 2))
    ground = np.c_[xy, 0.2 * xy[:, 0]]           # a slope: 8 m higher at x = 40
    c = ground_clearance(np.array([[2, 20, 0.5], [38, 20, 8.0]]), np.array([[2, 20, 1], [38, 20, 9]]), ground)
    assert abs(c[0] - 0.5) < 0.5 and abs(c[1] - 0.4) < 0.5
    assert np.isnan(ground_clearance(np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((0, 3)))).all()


def test_bad_vehicle_bounds_are_named():
    with pytest.raises(ValueError, match="vehicle length"):
        KindParams(vehicle_min_length=8.0, vehicle_max_length=7.0)
    assert ExtractParams().with_overrides({"kinds.tree_min_height": 4.0}).kinds.tree_min_height == 4.0


def test_kind_scores_count_found_and_named():
    inst = np.array([1] * 10 + [2] * 10 + [3] * 10 + [4] * 10)
    labels = np.array([0] * 10 + [1] * 30)     # 2, 3 and 4 merged into one segment: each IoU 1/3
    truth = {1: "pole", 2: "vehicle", 3: "vehicle", 4: "vehicle"}
    s = kind_scores(inst, truth, labels, ["pole", "vehicle"], min_points=5)
    assert s["pole"] == {"precision": 1.0, "recall": 1.0, "objects": 1, "named": 1}
    assert s["vehicle"] == {"precision": 1.0, "recall": 0.0, "objects": 3, "named": 1}


@pytest.mark.slow
def test_the_synthetic_scene_names_its_kinds(small_scan, small_extraction, tmp_path):
    ex = small_extraction
    kinds = [o.kind for o in ex.model.objects]
    assert all(k in KINDS for k in kinds)
    truth = {o.instance: ("debris heap" if o.kind == "building" and o.damage == "collapsed" else o.kind)
             for o in small_scan.scene.objects}
    s = kind_scores(small_scan.cloud.instance[ex.keep], truth, ex.segment_ids, kinds)
    # bench/kinds.py prints the figures on seeds the rules were not written on; this guards seed 0 at
    # 200k points, where the trees, the bushes and the collapsed building are seen well enough
    assert s["tree"]["precision"] >= 0.6 and s["tree"]["recall"] > 0
    assert s["bush"]["recall"] >= 0.5 and s["debris heap"]["recall"] == 1.0
    path = ex.model.to_json(tmp_path / "model.json")
    assert [o.kind for o in SemanticModel.from_json(path).objects] == kinds


def test_every_kind_belongs_to_one_area_class():
    from extractors.model import KINDS_OF_AREA

    owners = [area for kind in KINDS for area, kinds in KINDS_OF_AREA.items() if kind in kinds]
    assert len(owners) == len(KINDS) and sorted(k for ks in KINDS_OF_AREA.values() for k in ks) == sorted(KINDS)
    with pytest.raises(ValueError, match="a building object cannot be of kind 'tree'"):
        SemanticObject(0, "building", [0, 0, 0], [1, 1, 1], 10, [0.5, 0.5, 0.5], kind="tree")


def _kinds_site():
    def obj(i, area, lo, hi, kind, **kw):
        return SemanticObject(i, area, lo, hi, 500, [(a + b) / 2 for a, b in zip(lo, hi, strict=True)], kind=kind,
                              **kw)

    collapsed = {"state": "collapsed", "wall_share": 0.9, "roofline": 0.8}
    return SemanticModel(source="kinds", objects=[
        obj(0, "ground", [0, 0, -1], [60, 60, 0], "ground"),
        obj(1, "vegetation", [2, 2, 0], [6, 6, 8], "tree"),
        obj(2, "vegetation", [10, 2, 0], [11, 3, 1], "bush"),
        obj(3, "other", [15, 2, 0], [19.5, 4, 1.5], "vehicle"),
        obj(4, "other", [25, 2, 0], [25.3, 2.3, 6], "pole"),
        obj(5, "other", [26, 2, 7], [36, 2.1, 7.2], "cable"),
        obj(6, "building", [2, 20, 0], [12, 30, 3], "debris heap", damage=collapsed),
        obj(7, "building", [20, 20, 0], [30, 30, 9], "building"),
        obj(8, "other", [40, 40, 0], [40.5, 40.5, 0.4], "other")])


def test_kinds_become_individuals_of_their_classes():
    from sss_kb.ingest import ingest_model
    from sss_kb.objects import list_objects
    from sss_kb.site import read_site
    from sss_kb.store import KnowledgeBase
    from sss_kb.vocab import CLASS_OF_KIND, SITE_GRAPH, SPARQL_PREFIXES

    kb = KnowledgeBase()
    kb.ensure_ontology()
    ingest_model(kb, _kinds_site(), time="2026-05-04T09:30:00Z")
    site = {o.iri: o for o in read_site(kb)}
    kind_of = {o.iri: o.kind for o in site.values()}
    typed = {}
    for row in kb.query(SPARQL_PREFIXES + f"SELECT ?o ?c WHERE {{ GRAPH <{SITE_GRAPH}> {{ ?o a ?c }} }}", union=False):
        typed.setdefault(row["o"].value, set()).add(row["c"].value.split("#")[-1])
    for iri, kind in kind_of.items():
        area_class = {"ground": "Ground", "building": "Building", "vegetation": "Vegetation",
                      "other": "OtherObject"}[site[iri].area_class]
        assert area_class in typed[iri]
        assert (typed[iri] & set(CLASS_OF_KIND.values())) == ({CLASS_OF_KIND[kind]} if kind else set())
    # read back: the kinds with a class of their own; ground, building and other are their area's class
    assert sorted(k for k in kind_of.values() if k) == sorted(CLASS_OF_KIND)
    # through the subclass axioms: a tree is vegetation, a debris heap a building the victim rule sees
    heap = next(i for i, k in kind_of.items() if k == "debris heap")
    assert bool(kb.query(SPARQL_PREFIXES + f"ASK {{ <{heap}> a/rdfs:subClassOf* sss:Building }}"))
    rows = {o["iri"]: o for o in list_objects(kb)}
    assert {o["subclass"] for o in rows.values()} == set(CLASS_OF_KIND.values()) | {None}
    assert rows[heap]["kind"] == "building" and rows[heap]["subclass"] == "DebrisHeap"


@pytest.mark.slow
def test_the_kinds_classes_are_consistent_with_the_ontology_in_hermit():
    from sss_kb.ingest import ingest_model
    from sss_kb.ontology import hermit_is_consistent, merged_graph
    from sss_kb.store import KnowledgeBase

    kb = KnowledgeBase()
    ingest_model(kb, _kinds_site(), time="2026-05-04T09:30:00Z")
    assert hermit_is_consistent(merged_graph() + kb.data_graph())
    # the classes are disjoint where they must be: a pole cannot also be a vehicle
    kb.update("INSERT DATA { GRAPH <urn:g:by-hand> { "
              + " ".join(f"<{o}> a <https://w3id.org/sss/ontology#Vehicle> ." for o in
                         [r["o"].value for r in kb.query(
                             "SELECT ?o WHERE { ?o a <https://w3id.org/sss/ontology#Pole> }")]) + " } }")
    assert not hermit_is_consistent(merged_graph() + kb.data_graph())

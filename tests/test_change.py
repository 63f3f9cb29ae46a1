"""Change between two scans of one site: the same buildings matched, and a collapse between the scans.

In the knowledge base too: a building seen twice is one individual with two observations, and the height a
collapsed building lost is recorded on it, so that the damage update rule raises its damage level.
"""

from collections import Counter

import numpy as np
import pytest

from extractors.change import footprint_iou, height_loss_in_footprints, match_objects
from extractors.extract import extract
from extractors.synthetic import synthetic_scan
from sss_kb.ingest import ingest_model
from sss_kb.store import KnowledgeBase
from sss_kb.vocab import SITE_GRAPH, SPARQL_PREFIXES

POINTS, SIZE, SEED = 1_000_000, 100.0, 0


def truth_of(model, scan) -> dict[int, tuple[int, float]]:
    """Each extracted building's true building (instance) and their footprint IoU."""
    truth = [o for o in scan.scene.objects if o.kind == "building"]
    off = scan.cloud.offset
    objs = [o for o in model.objects if o.area_class == "building"]
    iou = footprint_iou(np.array([o.bbox_min for o in objs]), np.array([o.bbox_max for o in objs]),
                        np.array([o.bbox_min for o in truth]) + off, np.array([o.bbox_max for o in truth]) + off)
    return {o.id: (truth[int(iou[k].argmax())].instance, float(iou[k].max())) for k, o in enumerate(objs)}


def owners(scan, ex) -> dict[int, int]:
    """Each extracted building's true instance, by most of its points (a fragment too)."""
    inst = scan.cloud.instance[ex.keep]
    kinds = {o.instance: o.kind for o in scan.scene.objects}
    out = {}
    for o in ex.model.objects:
        if o.area_class == "building":
            t = Counter(inst[ex.segment_ids == o.id].tolist()).most_common(1)[0][0]
            if kinds.get(t) == "building":
                out[o.id] = t
    return out


@pytest.fixture(scope="module")
def first():
    scan = synthetic_scan(POINTS, seed=SEED, size=SIZE, scanners=3)
    ex = extract(scan.cloud)
    return scan, ex.model, ex


@pytest.fixture(scope="module")
def rescan():
    """The same scene from stations a few metres away."""
    scan = synthetic_scan(POINTS, seed=SEED, size=SIZE, scanners=3, moved=1)
    return scan, extract(scan.cloud)


def ingest(kb, scan, ex, hour):
    return ingest_model(kb, ex.model, time=f"2026-05-04T{hour:02d}:00:00Z", xyz=ex.xyz + scan.cloud.offset)


def test_a_rescan_from_where_the_robot_stands_now_finds_the_same_buildings(first, rescan):
    scan, model, _ = first
    again, ex = rescan
    moved = np.linalg.norm(again.cloud.scanner_origins - scan.cloud.scanner_origins, axis=1)
    assert (moved > 3).all() and (moved < 25).all()
    later = ex.model
    a, b = truth_of(model, scan), truth_of(later, again)
    matches = match_objects(model, later, min_iou=0.4)
    # never one building taken for another
    assert matches and all(a[m.before][0] == b[m.after][0] for m in matches)
    # every building both scans saw well is matched, one to one, with its height unchanged
    well = {a[i][0] for i in a if a[i][1] >= 0.7} & {b[j][0] for j in b if b[j][1] >= 0.7}
    assert len(well) >= 3 and well <= {a[m.before][0] for m in matches}
    assert len({m.after for m in matches}) == len(matches)
    assert all(m.height_loss < 0.1 for m in matches)


def test_a_building_seen_in_two_scans_is_one_individual_with_two_observations(first, rescan):
    scan, _, ex1 = first
    again, ex2 = rescan
    kb = KnowledgeBase()
    one, two = ingest(kb, scan, ex1, 9), ingest(kb, again, ex2, 11)
    assert two.site["matched"] > 0 and two.site["unseen"] < one.site["new"]
    of1, of2 = owners(scan, ex1), owners(again, ex2)
    size = {o.id: o.points for o in ex1.model.objects}
    size2 = {o.id: o.points for o in ex2.model.objects}
    both = set(of1.values()) & set(of2.values())
    assert len(both) >= 5
    for t in both:
        main1 = max((i for i in of1 if of1[i] == t), key=size.get)
        main2 = max((i for i in of2 if of2[i] == t), key=size2.get)
        # the same individual, its box the later scan's
        assert one.identities[main1] == two.identities[main2], t
        # the second scan adds no individual for it beyond the pieces one scan's segmentation cuts it into
        # (stray fragments of a few dozen points left out)
        pieces1 = {one.identities[i] for i in of1 if of1[i] == t and size[i] >= 200}
        pieces2 = {two.identities[i] for i in of2 if of2[i] == t and size2[i] >= 200}
        assert len(pieces1 | pieces2) <= max(len(pieces1), len(pieces2)), t
    # never one individual for two buildings
    holds: dict[str, set] = {}
    for report, of in ((one, of1), (two, of2)):
        for i, t in of.items():
            holds.setdefault(report.identities[i], set()).add(t)
    assert all(len(ts) == 1 for ts in holds.values())
    # each individual seen twice has both observations and the later one as its latest
    twice = {one.identities[i] for i in of1} & {two.identities[i] for i in of2}
    rows = kb.query(SPARQL_PREFIXES + f"""SELECT ?b (COUNT(DISTINCT ?scan) AS ?n) ?latestScan WHERE {{
        ?obs sosa:hasFeatureOfInterest ?b ; sss:extractedFrom ?scan .
        GRAPH <{SITE_GRAPH}> {{ ?b a sss:Building ; sss:latestObservation ?latest }}
        ?latest sss:extractedFrom ?latestScan }} GROUP BY ?b ?latestScan""")
    got = {r["b"].value: (int(r["n"].value), r["latestScan"].value) for r in rows}
    assert all(got[b] == (2, two.scan) for b in twice)
    # one geometry per individual, and the site's relations from it consistent
    boxes = kb.query(SPARQL_PREFIXES + "SELECT ?b (COUNT(?box) AS ?n) WHERE { ?b a sss:Building ; "
                     "sss:hasBoundingBox ?box } GROUP BY ?b HAVING (COUNT(?box) > 1)")
    assert list(boxes) == []
    from sss_kb.consistency import check_rcc8

    assert check_rcc8(kb, implied_dc=True).consistent


def test_a_building_that_collapsed_between_two_scans_lost_its_height(first):
    scan, model, ex = first
    seen = truth_of(model, scan)
    best = {}
    for inst, iou in seen.values():
        best[inst] = max(best.get(inst, 0.0), iou)
    standing = [o for o in scan.scene.objects if o.kind == "building" and o.damage != "collapsed" and o.levels >= 2]
    chosen = max(standing, key=lambda o: best.get(o.instance, 0.0))
    after = synthetic_scan(POINTS, seed=SEED, size=SIZE, scanners=3, collapsed=(chosen.instance,))
    assert [o.damage for o in after.scene.objects if o.instance == chosen.instance] == ["collapsed"]
    assert [o.bbox_min for o in after.scene.objects if o.kind == "tree"] == \
        [o.bbox_min for o in scan.scene.objects if o.kind == "tree"]
    loss = height_loss_in_footprints(model, after.cloud.xyz + after.cloud.offset)
    mine = [i for i, (inst, iou) in seen.items() if inst == chosen.instance and iou >= 0.5]
    others = [i for i, (inst, iou) in seen.items() if inst != chosen.instance and iou >= 0.5]
    assert mine and others
    assert all(loss[i] >= 0.5 for i in mine), {i: loss[i] for i in mine}
    assert all(loss.get(i, 0.0) < 0.1 for i in others), {i: loss.get(i) for i in others}

    # in the knowledge base: that building's individual records the loss, and the rules call it collapsed
    kb = KnowledgeBase()
    kb.ensure_ontology()
    before = ingest(kb, scan, ex, 9)
    later = extract(after.cloud)
    report = ingest(kb, after, later, 11)
    lost = report.site["height_loss"]
    assert {before.identities[i] for i in mine} <= set(lost)
    assert all(lost[before.identities[i]] >= 0.5 for i in mine)
    assert not {before.identities[i] for i in others} & {b for b, v in lost.items() if v >= 0.1}
    from sss_kb.rules import run_rules

    run_rules(kb)
    levels = {r["b"].value: r["level"].value.split("#")[-1] for r in kb.query(
        SPARQL_PREFIXES + "SELECT ?b ?level WHERE { ?b a sss:Building ; sss:hasDamageLevel ?level }")}
    assert all(levels[before.identities[i]] == "Collapsed" for i in mine), levels


def test_a_building_that_is_not_in_the_scene_cannot_collapse():
    with pytest.raises(ValueError, match="no building with instance"):
        synthetic_scan(2000, seed=SEED, size=60, scanners=1, collapsed=(999,))


def test_the_scan_tells_collapsed_buildings_from_standing_ones(first):
    """Each building matched to a true one by footprint has an estimate, collapsed exactly when it is.

    Telling damaged from intact is measured over twelve scenes by bench/damage.py (docs/benchmarks.md).
    """
    from extractors.evaluation import damage_confusion

    scan, model, _ = first
    off = scan.cloud.offset
    truth = [(list(o.bbox_min + off), list(o.bbox_max + off), o.damage) for o in scan.scene.objects
             if o.kind == "building"]
    c = damage_confusion(truth, model.objects)
    assert c["matched"] >= 5 and {level for level, _ in c["counts"]} >= {"none", "collapsed"}
    for (level, estimate), _ in c["counts"].items():
        assert estimate != "none" and (estimate == "collapsed") == (level == "collapsed")

"""The damage stage: each building's damage state from its wall share and its roofline.

On a synthetic scene in tests/test_change.py (the estimates against the truth); here the measures on
buildings of known shape, the footprint rectangle's invariants, the stage in the pipeline, and the
estimate in the knowledge base, where the rules read it.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from extractors.damage import NO_ESTIMATE, estimate_damage, footprint_rectangle, roofline_breaks
from extractors.model import SemanticModel, SemanticObject
from extractors.params import DamageParams, ExtractParams, KindParams
from extractors.pipeline import PipelineError, load_pipeline, pipeline_document
from sss_kb.ingest import ingest_model
from sss_kb.rules import run_rules
from sss_kb.site import read_site
from sss_kb.store import KnowledgeBase
from sss_kb.vocab import SITE_GRAPH, SPARQL_PREFIXES

STEP = 0.1


def facade(length, height, top=None):
    """A wall along x from 0 to ``length``, sampled every 10 cm up to ``top(u)`` (``height`` by default)."""
    u, z = np.meshgrid(np.arange(0, length, STEP), np.arange(0, height, STEP))
    keep = z <= (top(u) if top else height)
    return np.c_[u[keep], np.zeros(keep.sum()), z[keep]]


def house(length=12.0, width=8.0, height=6.0, top=None, every=False):
    """Four walls, the first one's top ``top(u)`` (every wall's with ``every``); points and their normals."""
    other = top if every else None
    walls = [facade(length, height, top), facade(length, height, other) + [0, width, 0],
             facade(width, height, other)[:, [1, 0, 2]], facade(width, height, other)[:, [1, 0, 2]] + [length, 0, 0]]
    normals = [np.tile(n, (len(w), 1)) for w, n in zip(walls, ([0, 1, 0], [0, 1, 0], [1, 0, 0], [1, 0, 0]),
                                                        strict=True)]
    return np.vstack(walls), np.vstack(normals).astype(float)


def rotated(xyz, degrees, shift=(0.0, 0.0)):
    t = math.radians(degrees)
    r = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    out = xyz.copy()
    out[:, :2] = xyz[:, :2] @ r.T + shift
    return out


@settings(max_examples=60, deadline=None)
@given(st.floats(2, 40), st.floats(1, 40), st.floats(0, 180), st.integers(0, 2**32 - 1))
def test_the_footprint_rectangle_holds_every_point_and_fits_a_rotated_rectangle(a, b, degrees, seed):
    rng = np.random.default_rng(seed)
    pts = rng.uniform([-a / 2, -b / 2], [a / 2, b / 2], (300, 2))
    pts = np.vstack([pts, [[-a / 2, -b / 2], [a / 2, -b / 2], [a / 2, b / 2], [-a / 2, b / 2]]])
    pts = rotated(np.c_[pts, np.zeros(len(pts))], degrees, (100.0, -50.0))[:, :2]
    centre, half, yaw = footprint_rectangle(pts)
    # the least area: the true rectangle's, never more
    assert 4 * half[0] * half[1] <= a * b * (1 + 1e-9)
    assert np.allclose(sorted(half), sorted([a / 2, b / 2]), atol=1e-6)
    assert half[0] >= half[1] and 0 <= yaw < math.pi
    c, s = math.cos(yaw), math.sin(yaw)
    d = pts - centre
    uv = np.c_[d[:, 0] * c + d[:, 1] * s, -d[:, 0] * s + d[:, 1] * c]
    assert (np.abs(uv) <= half + 1e-6).all()


@pytest.mark.parametrize("degrees", [0.0, 17.0, 45.0, 80.0])
def test_a_straight_roofline_has_no_breaks_and_a_sagging_one_does_whatever_the_orientation(degrees):
    whole, _ = house()
    assert roofline_breaks(rotated(whole, degrees)) == 0.0
    # the first wall's top sags in the middle, a slab fallen in: a third of that wall's columns break
    sagging, _ = house(top=lambda u: 6 - 0.5 * ((u > 4) & (u < 8)))
    assert roofline_breaks(rotated(sagging, degrees)) == pytest.approx(1 / 3 / 4, abs=0.03)


def test_a_wall_seen_in_too_few_columns_is_not_judged():
    strip = facade(1.2, 6.0)
    assert math.isnan(roofline_breaks(strip, DamageParams(min_columns=4)))


def test_walls_are_intact_a_broken_roofline_damaged_and_a_pile_collapsed():
    whole, n_whole = house()
    # every wall's top stepped: missing pieces along the whole roofline
    broken, n_broken = house(top=lambda u: 6 - 0.8 * (np.floor(u / 1.5) % 2), every=True)
    broken = broken + [40, 0, 0]
    rng = np.random.default_rng(1)
    pile = rng.uniform([80, 0, 0], [92, 8, 2.5], (6000, 3))
    n_pile = rng.normal(size=(6000, 3))
    n_pile[:, 2] = np.abs(n_pile[:, 2]) + 1.0       # slabs lying every way, most of them flat-ish
    n_pile /= np.linalg.norm(n_pile, axis=1, keepdims=True)
    few = rng.uniform([120, 0, 0], [121, 1, 3], (50, 3))
    xyz = np.vstack([whole, broken, pile, few, few + [10, 0, 0]])
    normals = np.vstack([n_whole, n_broken, n_pile, np.tile([1.0, 0, 0], (100, 1))])
    labels = np.repeat([0, 1, 2, 3, 4], [len(whole), len(broken), len(pile), 50, 50])
    d = estimate_damage(xyz, normals, labels, np.array([6, 6, 6, 6, 1]))
    assert [d.state_name(k) for k in range(5)] == ["intact", "damaged", "collapsed", None, None]
    assert d.wall_share[0] == 1.0 and d.wall_share[2] < 0.6 and d.roofline[1] > 0.4
    assert np.isnan(d.wall_share[3]) and np.isnan(d.wall_share[4])   # too few points; not a building
    off = estimate_damage(xyz, normals, labels, np.array([6, 6, 6, 6, 1]), DamageParams(enabled=False))
    assert (off.state == NO_ESTIMATE).all()


def test_the_airborne_profile_turns_the_stage_off_and_old_pipelines_still_run():
    assert ExtractParams.profile("airborne").damage.enabled is False
    doc = pipeline_document(ExtractParams().with_overrides({"damage.damaged_roofline": 0.3}))
    assert load_pipeline(doc).damage.damaged_roofline == 0.3
    # a pipeline saved before the damage stage (and the kinds and terrain after it) existed runs with its defaults
    older = {"pipeline": [s for s in doc["pipeline"] if s["stage"] not in ("damage", "kinds", "terrain")]}
    assert load_pipeline(older).damage == DamageParams() and load_pipeline(older).kinds == KindParams()
    early = {"pipeline": [doc["pipeline"][-1], *doc["pipeline"][:-1]]}
    with pytest.raises(PipelineError, match="out of order"):
        load_pipeline(early)
    with pytest.raises(PipelineError, match="damaged_roofline must lie in"):
        load_pipeline({"pipeline": [*older["pipeline"], {"stage": "damage", "damaged_roofline": 2}]})


def test_a_model_refuses_an_unknown_damage_state():
    with pytest.raises(ValueError, match="unknown damage state 'razed'"):
        SemanticObject(id=3, area_class="building", bbox_min=[0, 0, 0], bbox_max=[1, 1, 1], points=9,
                       centroid=[0, 0, 0], damage={"state": "razed"})


def building(oid, x, state, height=9.0):
    return SemanticObject(id=oid, area_class="building", bbox_min=[x, 0, 0], bbox_max=[x + 10, 8, height],
                          points=4000, centroid=[x + 5, 4, height / 2],
                          damage=None if state is None else {"state": state, "wall_share": 0.9, "roofline": 0.1})


LEVELS = SPARQL_PREFIXES + f"""
SELECT ?b ?estimate ?level WHERE {{
  GRAPH <{SITE_GRAPH}> {{ ?b a sss:Building . OPTIONAL {{ ?b sss:estimatedDamageLevel ?estimate }} }}
  OPTIONAL {{ ?b sss:hasDamageLevel ?level }}
}} ORDER BY ?b"""


def levels(kb):
    short = lambda t: None if t is None else t.value.split("#")[-1]  # noqa: E731
    return [(short(r["estimate"]), short(r["level"])) for r in kb.query(LEVELS)]


def test_the_estimate_reaches_the_site_the_rules_read_it_and_a_later_scan_does_not_lower_it():
    kb = KnowledgeBase()
    kb.ensure_ontology()
    first = SemanticModel("monday", [building(0, 0, "intact"), building(1, 30, "damaged"),
                                     building(2, 60, "collapsed", 3.0), building(3, 90, None)])
    ingest_model(kb, first, time="2026-05-04T08:00:00Z")
    assert [o.damage for o in read_site(kb)] == ["intact", "damaged", "collapsed", None]
    run_rules(kb)
    assert levels(kb) == [("NoDamage", "NoDamage"), ("MediumDamage", "MediumDamage"),
                          ("Collapsed", "Collapsed"), (None, None)]
    # a later view finds the damaged one intact (a better view of its whole side) and the first damaged
    later = SemanticModel("tuesday", [building(10, 0.2, "damaged"), building(11, 30.2, "intact"),
                                      building(12, 60.2, "collapsed", 3.0), building(13, 90.2, "collapsed", 3.0)])
    report = ingest_model(kb, later, time="2026-05-04T12:00:00Z")
    assert report.site["matched"] == 4 and report.site["new"] == 0
    run_rules(kb)
    assert levels(kb) == [("MediumDamage", "MediumDamage"), ("MediumDamage", "MediumDamage"),
                          ("Collapsed", "Collapsed"), ("Collapsed", "Collapsed")]

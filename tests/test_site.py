"""The site across scans: matching objects of two scans, and what a scan changes on the site."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment

from extractors.model import SemanticModel, SemanticObject
from sss_kb.site import SLIVER, SiteObject, _assignment, _meeting, _overlap, fuse

T1, T2, T3 = "2026-05-04T09:00:00+00:00", "2026-05-04T11:00:00+00:00", "2026-05-04T13:00:00+00:00"


def boxes(seed: int, n: int, spread: float = 60.0):
    rng = np.random.default_rng(seed)
    lo = rng.uniform(0, spread, (n, 2))
    return lo, lo + rng.uniform(0.2, 12, (n, 2))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31), st.integers(1, 40), st.integers(1, 40))
def test_the_r_tree_finds_every_pair_of_footprints_that_meet(seed, m, n):
    a0, a1 = boxes(seed, m)
    b0, b1 = boxes(seed + 1, n)
    k, l_ = _meeting(a0, a1, b0, b1)
    grown = np.prod(np.clip(np.minimum(a1[:, None] + SLIVER, b1[None]) - np.maximum(a0[:, None] - SLIVER, b0[None]),
                            0, None), axis=2) > 0
    touching = (np.minimum(a1[:, None] + SLIVER, b1[None]) >= np.maximum(a0[:, None] - SLIVER, b0[None])).all(axis=2)
    found = set(zip(k.tolist(), l_.tolist(), strict=True))
    assert {tuple(p) for p in np.argwhere(grown)} <= found <= {tuple(p) for p in np.argwhere(touching)}


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31), st.integers(1, 30), st.integers(1, 30), st.sampled_from([0.2, 0.5]))
def test_the_assignment_per_group_is_as_good_as_the_whole_one(seed, m, n, min_iou):
    a0, a1 = boxes(seed, m, 30)
    b0, b1 = boxes(seed + 7, n, 30)
    i, j = _meeting(a0, a1, b0, b1)
    inter = _overlap(a0[i], a1[i], b0[j], b1[j])
    iou = inter / (np.prod(a1 - a0, axis=1)[i] + np.prod(b1 - b0, axis=1)[j] - inter)
    pairs = _assignment(i, j, iou, min_iou, m)
    dense = np.zeros((m, n))
    dense[i, j] = np.where(iou >= min_iou, iou, 0.0)
    rows, cols = linear_sum_assignment(-dense)
    assert len({r for r, _ in pairs}) == len(pairs) == len({c for _, c in pairs})   # one to one
    assert all(dense[r, c] >= min_iou for r, c in pairs)
    assert sum(dense[r, c] for r, c in pairs) >= dense[rows, cols].sum() - 1e-9


def house(i, x, top, points=900):
    return SemanticObject(id=i, area_class="building", bbox_min=[x, 0, 0], bbox_max=[x + 10, 8, top], points=points,
                          centroid=[x + 5, 4, top / 2])


def site_of(objs, time=T2):
    return [SiteObject(f"urn:b{o.id}", "building", tuple(o.bbox_min), tuple(o.bbox_max), tuple(o.centroid), o.points,
                       "POLYGON EMPTY", f"urn:obs-{o.id}", time) for o in objs]


def fused(site, objs, time, **kw):
    ids = [o.id for o in objs]
    return fuse(site, SemanticModel("scan", objs), observations={i: f"urn:new-obs-{i}" for i in ids},
                new_iris={i: f"urn:new-{i}" for i in ids}, time=time, footprints={i: "POLYGON EMPTY" for i in ids},
                **kw)


def test_an_older_scan_adds_its_observation_and_leaves_the_geometry():
    site = site_of([house(0, 0, 9)])
    f = fused(site, [house(5, 0.3, 4)], T1)
    (b,) = f.objects
    assert f.identities == {5: "urn:b0"} and b.bbox_max[2] == 9 and b.latest == "urn:obs-0" and not f.height_loss


def test_an_object_the_scan_missed_keeps_its_latest_observation():
    site = site_of([house(0, 0, 9), house(1, 40, 6)])
    f = fused(site, [house(7, 40.2, 6)], T3)
    kept = {o.iri: o for o in f.objects}["urn:b0"]
    assert kept == site[0] and f.unseen == 1 and f.matched == 1 and f.new == 0


def test_height_lost_over_two_scans_compounds():
    site = site_of([house(0, 0, 10)])
    once = fused(site, [house(1, 0, 8)], T2)
    twice = fused(once.objects, [house(2, 0, 4)], T3)
    # 20 % then half of what was left: 60 % of the first height, never more than all of it
    assert abs(once.height_loss["urn:b0"] - 0.2) < 1e-9 and abs(twice.height_loss["urn:b0"] - 0.6) < 1e-9


def test_points_in_the_footprint_of_a_building_found_in_no_object_tell_its_height_loss():
    site = site_of([house(0, 0, 12)])
    rng = np.random.default_rng(0)
    rubble = np.c_[rng.uniform(1, 9, (400, 2)), rng.uniform(0, 3, 400)]
    f = fused(site, [], T3, xyz=rubble)
    assert f.unseen == 1 and 0.7 < f.height_loss["urn:b0"] < 0.8


def test_a_piece_inside_a_larger_segment_is_the_same_individual():
    strip = SemanticObject(id=9, area_class="building", bbox_min=[9.9, 2, 0], bbox_max=[10.1, 4, 5], points=40,
                           centroid=[10, 3, 2])
    f = fused([], [house(0, 0, 9), strip], T1)
    assert f.identities == {0: "urn:new-0", 9: "urn:new-0"} and f.new == 1 and len(f.objects) == 1
    assert f.objects[0].points == 940 and f.objects[0].latest == "urn:new-obs-0"

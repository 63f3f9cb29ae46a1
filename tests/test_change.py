"""Change between two scans of one site: the same buildings matched, and a collapse between the scans."""

import numpy as np
import pytest

from extractors.change import footprint_iou, height_loss_in_footprints, match_objects
from extractors.extract import extract
from extractors.synthetic import synthetic_scan

POINTS, SIZE, SEED = 1_000_000, 100.0, 0


def truth_of(model, scan) -> dict[int, tuple[int, float]]:
    """Each extracted building's true building (instance) and their footprint IoU."""
    truth = [o for o in scan.scene.objects if o.kind == "building"]
    off = scan.cloud.offset
    objs = [o for o in model.objects if o.area_class == "building"]
    iou = footprint_iou(np.array([o.bbox_min for o in objs]), np.array([o.bbox_max for o in objs]),
                        np.array([o.bbox_min for o in truth]) + off, np.array([o.bbox_max for o in truth]) + off)
    return {o.id: (truth[int(iou[k].argmax())].instance, float(iou[k].max())) for k, o in enumerate(objs)}


@pytest.fixture(scope="module")
def first():
    scan = synthetic_scan(POINTS, seed=SEED, size=SIZE, scanners=3)
    return scan, extract(scan.cloud).model


def test_a_rescan_from_where_the_robot_stands_now_finds_the_same_buildings(first):
    scan, model = first
    again = synthetic_scan(POINTS, seed=SEED, size=SIZE, scanners=3, moved=1)
    moved = np.linalg.norm(again.cloud.scanner_origins - scan.cloud.scanner_origins, axis=1)
    assert (moved > 3).all() and (moved < 25).all()
    later = extract(again.cloud).model
    a, b = truth_of(model, scan), truth_of(later, again)
    matches = match_objects(model, later, min_iou=0.4)
    # never one building taken for another
    assert matches and all(a[m.before][0] == b[m.after][0] for m in matches)
    # every building both scans saw well is matched, one to one, with its height unchanged
    well = {a[i][0] for i in a if a[i][1] >= 0.7} & {b[j][0] for j in b if b[j][1] >= 0.7}
    assert len(well) >= 3 and well <= {a[m.before][0] for m in matches}
    assert len({m.after for m in matches}) == len(matches)
    assert all(m.height_loss < 0.1 for m in matches)


def test_a_building_that_collapsed_between_two_scans_lost_its_height(first):
    scan, model = first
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


def test_a_building_that_is_not_in_the_scene_cannot_collapse():
    with pytest.raises(ValueError, match="no building with instance"):
        synthetic_scan(2000, seed=SEED, size=60, scanners=1, collapsed=(999,))

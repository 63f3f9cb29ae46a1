"""The extraction pipeline against ground truth: the synthetic scene, sample_c.las and ISPRS sample 11.

Thresholds sit a little under what the pipeline reaches; bench/extract.py
prints the figures.
"""

import json
import struct

import numpy as np
import pytest
from conftest import SHARED_DATA, needs_data, run_sss

from extractors.evaluation import best_iou, class_scores, ground_errors, reference_mask
from extractors.extract import PROFILES, ExtractParams, extract
from extractors.io import read_cloud
from extractors.model import SemanticModel
from extractors.pointcloud import PointCloud
from extractors.space import STATUS_NAMES


def test_synthetic_scene_per_class_accuracy(extracted_scan):
    scan, ex = extracted_scan
    truth = scan.cloud.classification[ex.keep]
    s = class_scores(truth, ex.codes)
    # on this scan the pipeline reaches OA 0.996, recall ground 0.999, building 0.990, vegetation 0.934,
    # other 0.926 (0.776 when the ground extension also takes the flat tops of crushed cars)
    assert s["overall_accuracy"] >= 0.97
    assert s["ground"]["recall"] >= 0.97 and s["ground"]["precision"] >= 0.97
    assert s["building"]["recall"] >= 0.95 and s["building"]["precision"] >= 0.95
    assert s["vegetation"]["recall"] >= 0.9 and s["vegetation"]["precision"] >= 0.95
    assert s["other"]["recall"] >= 0.85


def test_synthetic_buildings_are_segmented(extracted_scan):
    scan, ex = extracted_scan
    inst = scan.cloud.instance[ex.keep]
    buildings = [o.instance for o in scan.scene.objects if o.kind == "building"]
    iou = best_iou(inst, ex.segment_ids, buildings)
    # on this scan 11 of 13 buildings reach IoU >= 0.8; the misses are far buildings seen only as
    # scattered wall pieces. The 90 % target holds over the six scenes of bench/extract.py (71 of 77);
    # this guards one of them.
    assert np.mean([v >= 0.8 for v in iou.values()]) >= 0.8
    # every large, well-seen building is one object
    big = [b for b in buildings if (inst == b).sum() > 20000]
    assert big and all(iou[b] >= 0.9 for b in big)


def test_ground_growth_beats_the_single_plane_on_the_hill(extracted_scan):
    from dataclasses import replace

    from extractors.area import classify_area

    scan, ex = extracted_scan
    truth = scan.cloud.classification[ex.keep]
    hill = scan.scene.hill
    on_hill = np.hypot(ex.xyz[:, 0] - hill["x"], ex.xyz[:, 1] - hill["y"]) < 2 * hill["sigma"]
    plane = classify_area(ex.xyz, ex.normals, replace(ex.params.area, ground_method="plane"),
                          curvature=ex.prep.curvature, planarity=ex.prep.planarity)
    g = truth == 2
    recall_growth = (ex.area.codes[g & on_hill] == 2).mean()
    recall_plane = (plane.codes[g & on_hill] == 2).mean()
    assert recall_growth >= 0.97 and recall_growth > recall_plane + 0.2


def test_cable_cells_need_attention(extracted_scan):
    scan, ex = extracted_scan
    cable = [o.instance for o in scan.scene.objects if o.kind == "cable"]
    assert cable
    # a 3 cm cable returns a handful of points, too few for the radius filter: space cells
    # are classified from the raw points
    pts = scan.cloud.xyz[scan.cloud.instance == cable[0]]
    assert len(pts) >= 5
    ijk = np.floor((pts - ex.space.origin) / ex.space.cell).astype(int)
    statuses = {int(ex.space.status[tuple(c)]) for c in np.unique(ijk, axis=0)}
    assert STATUS_NAMES.index("attention_needed") in statuses


def test_model_round_trips_through_json(extracted_scan, tmp_path):
    _, ex = extracted_scan
    path = tmp_path / "model.json"
    ex.model.to_json(path)
    back = SemanticModel.from_json(path)
    assert back == ex.model
    assert back.params == ExtractParams().to_dict()
    assert ExtractParams.from_dict(back.params).to_dict() == back.params   # the saved values rerun the same way
    # world coordinates: the synthetic scan sits at a UTM-like offset
    b = max(back.objects, key=lambda o: o.points)
    assert b.bbox_min[0] > 400000 and all(lo <= hi for lo, hi in zip(b.bbox_min, b.bbox_max, strict=True))
    assert {c.status for c in back.space_cells} >= {"free", "dangerous"}


def test_model_json_errors_name_the_problem(tmp_path):
    with pytest.raises(ValueError, match="not valid JSON: line 1"):
        SemanticModel.from_json("{ nope")
    with pytest.raises(ValueError, match="format"):
        SemanticModel.from_json(json.dumps({"source": "x"}))
    bad = {"format": "sss-semantic-model/1", "source": "x",
           "objects": [{"id": 0, "area_class": "castle", "bbox_min": [0, 0, 0], "bbox_max": [1, 1, 1],
                        "points": 1, "centroid": [0, 0, 0]}]}
    with pytest.raises(ValueError, match="castle"):
        SemanticModel.from_json(json.dumps(bad))


def test_parameters_overrides_and_profiles():
    p = ExtractParams().with_overrides({"area.cell": 3.0, "segment.distance": 0.3})
    assert p.area.cell == 3.0 and p.segment.distance == 0.3 and p.preprocess == ExtractParams().preprocess
    assert p.to_dict()["area"]["major_fraction"] == 0.3
    assert ExtractParams().with_overrides({"area.grid": "2d"}).area.major == 0.2
    with pytest.raises(ValueError, match="unknown parameter"):
        ExtractParams().with_overrides({"area.nope": 1})
    with pytest.raises(ValueError, match="grid"):
        ExtractParams().with_overrides({"area.grid": "4d"})
    air = ExtractParams.profile("airborne")
    assert air.area.ground_method == "surface" and air.preprocess.normal_radius == PROFILES["airborne"][
        "preprocess.normal_radius"]
    with pytest.raises(ValueError, match="profile"):
        ExtractParams.profile("underwater")


@pytest.mark.slow
def test_bad_clouds_are_refused():
    with pytest.raises(ValueError, match="empty"):
        extract(PointCloud(np.zeros((0, 3))))
    lone = PointCloud(np.array([[0.0, 0, 0], [50, 50, 50], [100, 0, 0]]))
    with pytest.raises(ValueError, match="no point survived"):
        extract(lone)
    # a 20 m patch of ground written in millimetres: the error names the extent and the unit option
    rng = np.random.default_rng(0)
    mm = np.c_[rng.uniform(0, 20000, (40000, 2)), rng.normal(0, 5, 40000)]
    with pytest.raises(ValueError, match=r"40,000 points over 1999\d\.\d x 1999\d\.\d x .*--units"):
        extract(PointCloud(mm))
    assert (extract(PointCloud(mm / 1000)).codes == 2).mean() > 0.9


@needs_data
def test_sample_c_building_against_ground():
    c = read_cloud(SHARED_DATA / "sample_c.las")
    ex = extract(c, ExtractParams.profile("airborne"))
    truth = c.classification[ex.keep]
    m = np.isin(truth, [2, 6])
    s = class_scores(truth[m], ex.codes[m], {"ground": 2, "building": 6})
    # the pipeline reaches OA 0.999, recall ground 1.000, building 0.999 (labelling all "building" scores 0.90)
    assert s["overall_accuracy"] >= 0.97
    assert s["ground"]["recall"] >= 0.95 and s["building"]["recall"] >= 0.95


@needs_data
def test_isprs_sample_11_total_error():
    c = read_cloud(SHARED_DATA / "isprs_samp11.pcd")
    ref = read_cloud(SHARED_DATA / "isprs_samp11_ground.pcd")
    truth = reference_mask(c.xyz + c.offset, ref.xyz + ref.offset)
    assert truth.sum() >= 21786
    ex = extract(c, ExtractParams.profile("airborne"))
    pred = np.zeros(len(c), bool)
    pred[np.flatnonzero(ex.keep)[ex.codes == 2]] = True   # dropped points count as not ground
    e = ground_errors(truth, pred)
    # the pipeline reaches a total of 8.2 % (type I 8.4 %, type II 7.9 %); in bench/extract.py SMRF
    # reaches 8.4 % at the best of 96 settings, CSF 27.7 % at the best of 9
    assert e["total"] <= 0.09
    assert e["type_i"] <= 0.10 and e["type_ii"] <= 0.10


@needs_data
def test_autzen_in_feet_keeps_its_labelled_ground():
    # only part of Autzen's ground is labelled (most "unclassified" points lie on the ground too),
    # so only the recall of the labelled ground means something here
    from scipy.spatial import cKDTree

    c = read_cloud(SHARED_DATA / "autzen_trim.laz")
    truth = c.classification == 2
    # 70 % of the unclassified points lie within 0.5 m of the labelled ground next to them
    _, near = cKDTree(c.xyz[truth, :2]).query(c.xyz[~truth, :2], k=8)
    above = c.xyz[~truth, 2] - np.median(c.xyz[truth, 2][near], axis=1)
    assert (np.abs(above) < 0.5).mean() > 0.6
    ex = extract(c, ExtractParams.profile("airborne"))
    pred = np.zeros(len(c), bool)
    pred[np.flatnonzero(ex.keep)[ex.codes == 2]] = True
    # the pipeline finds 0.995 of the labelled ground
    assert ground_errors(truth, pred)["type_i"] <= 0.03


@needs_data
def test_unlabelled_dense_tile_gets_a_sane_model():
    c = read_cloud(SHARED_DATA / "lone-star.copc.laz")
    ex = extract(c, ExtractParams.profile("airborne"))
    assert len(ex.codes) == ex.keep.sum() >= 0.95 * len(c)
    assert set(np.unique(ex.codes)) <= {1, 2, 5, 6}
    ground, veg = ex.xyz[ex.codes == 2, 2], ex.xyz[ex.codes == 5, 2]
    assert len(ground) and len(veg) and np.median(ground) < np.median(veg)
    assert ex.model.objects and sum(o.points for o in ex.model.objects) <= len(ex.codes)


def _png_size(path):
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", head[16:24])


@pytest.mark.e2e
@pytest.mark.slow
def test_cli_extract_writes_model_labels_and_figures(tmp_path):
    scan_file = tmp_path / "scan.laz"
    run_sss("scene", "synth", "--out", scan_file, "--points", 120000, "--scanners", 2, check=True)
    out = tmp_path / "model.json"
    labels = tmp_path / "labelled.las"
    figs = tmp_path / "figs"
    r = run_sss("extract", scan_file, "--out", out, "--labels-out", labels, "--figures", figs,
                "--segment-distance", 0.25, "--area-ground-extension", check=True)
    assert "parameters:" in r.stdout and "objects:" in r.stdout and "seconds:" in r.stdout
    model = SemanticModel.from_json(out)
    assert model.params["segment"]["distance"] == 0.25
    assert model.objects and model.space_cells
    # the buildings per damage state, as the model holds them
    states = [o.damage["state"] for o in model.objects if o.damage]
    judged = sum(o.area_class == "building" for o in model.objects)
    assert (f"building damage (of {judged}): intact {states.count('intact')}, damaged {states.count('damaged')}, "
            f"collapsed {states.count('collapsed')}, not judged {judged - len(states)}") in r.stdout
    lab = read_cloud(labels)
    assert len(lab) == model.stats["kept_points"]
    assert set(np.unique(lab.classification)) <= {1, 2, 5, 6}
    assert lab.normals is not None and lab.instance is not None
    names = sorted(p.name for p in figs.glob("*.png"))
    assert names == sorted(f"{k}_{v}.png" for k in ("area", "segments", "space") for v in ("perspective", "top"))
    for p in figs.glob("*.png"):
        w, h = _png_size(p)
        assert w > 400 and h > 400


@pytest.mark.e2e
def test_cli_extract_help_lists_every_parameter():
    r = run_sss("extract", "--help", check=True)
    p = ExtractParams()
    for group in ("preprocess", "space", "area", "segment"):
        for name in getattr(p, group).to_dict():
            assert f"--{group}-{name.replace('_', '-')}" in r.stdout


@pytest.mark.e2e
def test_cli_extract_bad_input(tmp_path):
    bad = tmp_path / "bad.xyz"
    bad.write_text("1 2 3\n4 5 nan\n")
    r = run_sss("extract", bad)
    assert r.returncode == 1 and "NaN" in r.stderr
    r = run_sss("extract", tmp_path / "missing.las")
    assert r.returncode == 1 and "missing.las" in r.stderr

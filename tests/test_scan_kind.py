"""`--profile auto`: the kind of scan and its cells, chosen from the cloud itself."""

from dataclasses import replace

import numpy as np
import pytest
from conftest import SHARED_DATA, needs_data, run_sss
from hypothesis import given, settings
from hypothesis import strategies as st

from extractors.evaluation.real_scans import LABELLED_SCANS
from extractors.extract import params_for
from extractors.io import read_cloud
from extractors.model import SemanticModel
from extractors.params import ExtractParams
from extractors.pointcloud import PointCloud
from extractors.scan_kind import AIRBORNE_MIN_CELL, airborne_overrides, measure_scan, scan_kind, terrestrial_overrides


@needs_data
@pytest.mark.parametrize("scan", LABELLED_SCANS, ids=lambda s: s.file)
def test_every_labelled_real_scan_is_airborne(scan):
    kind = scan_kind(read_cloud(SHARED_DATA / scan.file))
    assert kind.profile == "airborne", kind.text()
    assert kind.overrides["area.cell"] >= AIRBORNE_MIN_CELL


@needs_data
def test_the_sparsest_scan_gets_larger_cells_and_radii_than_the_densest():
    sparse = scan_kind(read_cloud(SHARED_DATA / "isprs_samp54.txt"))
    dense = scan_kind(read_cloud(SHARED_DATA / "ign_lidarhd_77055_627760.laz"))
    assert sparse.measures["points_per_m2"] < 2 < 20 < dense.measures["points_per_m2"]
    assert sparse.overrides["area.cell"] > dense.overrides["area.cell"] == AIRBORNE_MIN_CELL
    # points 2 m apart keep their neighbours: the radii grow past the profile's 3 m
    assert sparse.overrides["preprocess.filter_radius"] > ExtractParams.profile("airborne").preprocess.filter_radius
    assert "preprocess.filter_radius" not in dense.overrides


def test_a_synthetic_terrestrial_scan_is_terrestrial_with_or_without_its_scanner_positions(small_scan):
    cloud = small_scan.cloud
    kind = scan_kind(cloud)
    assert kind.profile == "terrestrial" and "scanner position" in kind.reasons[0]
    blind = scan_kind(replace(cloud, scanner_origins=None, scanner_index=None))
    assert blind.profile == "terrestrial" and "vertical" in blind.reasons[0]
    params, choice = params_for(cloud)
    assert choice["profile"] == "terrestrial" and params.segment == ExtractParams().segment


def test_a_sparse_terrestrial_scan_gets_radii_that_reach_its_far_points(small_scan, small_extraction):
    from extractors.evaluation import class_scores
    from extractors.extract import extract

    kind = scan_kind(small_scan.cloud)    # 200k points over 150 m: the far parts are sparse
    reach = kind.measures["filter_reach_m"]
    assert reach > 0.3 and "farther than the paper's radii" in kind.reasons[-1]
    assert kind.overrides == terrestrial_overrides(kind.measures)
    assert reach <= kind.overrides["preprocess.filter_radius"] < reach + 0.05
    truth = small_scan.cloud.classification

    def scored(ex):   # dropped points count wrong
        pred = np.zeros(len(truth), np.uint8)
        pred[ex.keep] = ex.codes
        return class_scores(truth, pred)["overall_accuracy"], ex.keep.mean()

    paper_oa, paper_kept = scored(small_extraction)            # the paper's 0.3 m
    auto_oa, auto_kept = scored(extract(small_scan.cloud, params_for(small_scan.cloud)[0]))
    assert auto_kept > paper_kept + 0.05 and auto_oa > paper_oa + 0.05
    # the radii alone, with the ground growth's voxels as they were, grow hardly any ground from the seed here
    radii = {k: v for k, v in kind.overrides.items() if k.startswith("preprocess.")}
    alone_oa, _ = scored(extract(small_scan.cloud, ExtractParams().with_overrides(radii)))
    assert alone_oa < auto_oa - 0.2


def test_a_dense_terrestrial_scan_keeps_the_papers_radii():
    assert terrestrial_overrides({"filter_reach_m": 0.27}) == {}


@settings(max_examples=30, deadline=None)
@given(st.floats(0.0, 3.0))
def test_terrestrial_radii_are_the_papers_or_the_reach_rounded_up(reach):
    out = terrestrial_overrides({"filter_reach_m": reach})
    if reach <= 0.3:
        assert out == {}
    else:
        r = out["preprocess.filter_radius"]
        assert r == out["preprocess.normal_radius"] and reach <= r < reach + 0.05 + 1e-9
        assert abs(r * 20 - round(r * 20)) < 1e-9
        assert out["area.ground_voxel"] == max(0.25, r / 2) and out["area.ground_link"] == max(0.6, r)


def test_later_returns_decide_airborne():
    rng = np.random.default_rng(2)
    ground = np.c_[rng.uniform(0, 30, (3000, 2)), rng.normal(0, 0.02, 3000)]
    wall = np.c_[np.full(3000, 15.0), rng.uniform(0, 30, 3000), rng.uniform(0, 10, 3000)]
    xyz = np.vstack([ground, wall])      # walls enough for a terrestrial scan ...
    number = np.where(rng.random(6000) < 0.2, 2, 1).astype(np.uint8)
    cloud = PointCloud(xyz, return_number=np.ones(6000, np.uint8), number_of_returns=number)
    kind = scan_kind(cloud)              # ... but the pulses went through foliage
    assert kind.profile == "airborne" and "later returns" in kind.reasons[0]
    assert scan_kind(PointCloud(xyz)).profile == "terrestrial"


def test_too_few_points_to_tell_is_named():
    with pytest.raises(ValueError, match="too few to tell"):
        scan_kind(PointCloud(np.zeros((5, 3))))


@settings(max_examples=60, deadline=None)
@given(st.floats(0.05, 500.0), st.floats(0.05, 500.0), st.floats(0.01, 5.0))
def test_denser_scans_never_get_larger_cells(d1, d2, spacing):
    a = airborne_overrides({"points_per_m2": min(d1, d2), "spacing_m": spacing})
    b = airborne_overrides({"points_per_m2": max(d1, d2), "spacing_m": spacing})
    assert b["area.cell"] <= a["area.cell"] and b["area.cell"] >= AIRBORNE_MIN_CELL
    assert a["area.cell"] == a["area.cell_height"]
    # a roof's column holds at least twice min_cell_points points
    assert a["area.cell"] ** 2 * min(d1, d2) >= 60 - 1e-9 or a["area.cell"] == AIRBORNE_MIN_CELL


def test_measures_are_repeatable_and_name_the_spacing():
    rng = np.random.default_rng(0)
    cloud = PointCloud(np.c_[rng.uniform(0, 40, (16000, 2)), rng.normal(0, 0.01, 16000)])
    m = measure_scan(cloud)
    assert m == measure_scan(cloud)
    assert 0.1 < m["spacing_m"] < 0.3 and m["vertical_share"] < 0.05


@pytest.mark.e2e
@needs_data
def test_sss_extract_chooses_says_why_and_saves_the_choice(tmp_path):
    out, labels = tmp_path / "model.json", tmp_path / "L.las"
    source = SHARED_DATA / "ign_lidarhd_77055_627760.laz"
    r = run_sss("extract", source, "--out", out, "--labels-out", labels, "--quiet", check=True)
    assert "profile auto: airborne, since" in r.stdout and "later returns" in r.stdout
    # the header's offsets are 0 with coordinates in the millions: the labels are written all the same
    lab, src = read_cloud(labels), read_cloud(source)
    assert len(lab) > 60000 and np.allclose(lab.world.min(axis=0), src.world.min(axis=0), atol=0.5)
    model = SemanticModel.from_json(out)
    assert model.stats["profile"]["profile"] == "airborne" and model.stats["profile"]["chosen"] == "auto"
    assert model.params["area"]["ground_method"] == "surface"
    assert model.params["area"]["cell"] == model.stats["profile"]["overrides"]["area.cell"]
    # an explicit profile is taken as asked (and a flag wins over a profile, as over auto)
    r = run_sss("extract", SHARED_DATA / "sample_c.las", "--out", out, "--quiet", "--profile", "terrestrial")
    assert "profile terrestrial (as asked)" in r.stdout
    assert r.returncode == 1 and "too sparse for a 0.3 m radius filter" in r.stderr


@needs_data
def test_a_flag_wins_over_what_auto_derived():
    cloud = read_cloud(SHARED_DATA / "sample_c.las")
    params, choice = params_for(cloud, overrides={"area.cell": 5.0})
    assert choice["overrides"]["area.cell"] == 3.5 and params.area.cell == 5.0


def test_a_large_cloud_is_measured_on_a_thinned_tree_with_about_the_same_figures(small_scan, monkeypatch):
    import extractors.scan_kind as kind

    full = measure_scan(small_scan.cloud)
    monkeypatch.setattr(kind, "TREE_POINTS", len(small_scan.cloud) // 4)     # every 4th point
    thin = measure_scan(small_scan.cloud)
    assert abs(thin["spacing_m"] / full["spacing_m"] - 1) < 0.3
    assert abs(thin["vertical_share"] - full["vertical_share"]) < 0.05
    assert thin["points_per_m2"] == full["points_per_m2"]
    assert scan_kind(replace(small_scan.cloud, scanner_origins=None, scanner_index=None)).profile == "terrestrial"

"""The synthetic disaster scene and its simulated terrestrial laser scan."""

import json

import numpy as np
import pytest
from conftest import run_sss

from extractors.io import read_cloud, write_las
from extractors.synthetic import build_scene, hill_slope_deg, surface_sample, synthetic_scan


def test_scene_holds_what_a_disaster_site_holds():
    scene = build_scene(seed=0)
    kinds = {o.kind for o in scene.objects}
    assert {"ground", "building", "tree", "bush", "vehicle", "pole", "cable"} <= kinds
    damage = {o.damage for o in scene.objects if o.kind == "building"}
    assert {"none", "collapsed"} <= damage and len(damage) >= 4
    slopes = hill_slope_deg(np.linspace(0, 60, 600), scene.hill)
    assert slopes.max() > 40 - 1 and slopes.max() < 45 and (slopes > 5).any() and (slopes < 5).any()
    assert set(np.unique(scene.tri_class)) == {1, 2, 5, 6}


def test_scan_is_deterministic_and_labelled(small_scan):
    c = small_scan.cloud
    assert len(c) == 200_000
    again = synthetic_scan(200_000, seed=0, scanners=2)
    assert np.array_equal(again.cloud.xyz, c.xyz) and np.array_equal(again.cloud.instance, c.instance)
    other = synthetic_scan(20_000, seed=1, scanners=1)
    assert not np.allclose(other.cloud.xyz[:100], c.xyz[:100])
    assert set(np.unique(c.classification)) == {1, 2, 5, 6}
    # every point lies within the scanner's range and carries its instance
    d = np.linalg.norm(c.xyz - c.scanner_origins[c.scanner_index], axis=1)
    assert d.max() <= small_scan.model.max_range + 0.05 and d.min() >= small_scan.model.min_range - 0.05
    truth = {o["instance"]: o for o in small_scan.ground_truth()["objects"]}
    for inst in np.unique(c.instance):
        assert int(inst) in truth
    # points of a building lie in (or within noise of) its ground-truth box
    b = next(o for o in truth.values() if o["kind"] == "building" and (c.instance == o["instance"]).sum() > 100)
    pts = c.xyz[c.instance == b["instance"]]
    assert (pts >= np.array(b["bbox_min"]) - 0.5).all() and (pts <= np.array(b["bbox_max"]) + 0.5).all()


def test_ground_truth_round_trips_through_las(small_scan, tmp_path):
    path = write_las(small_scan.cloud, tmp_path / "scan.laz")
    r = read_cloud(path)
    assert np.array_equal(r.classification, small_scan.cloud.classification)
    assert np.array_equal(r.instance, small_scan.cloud.instance)
    assert np.allclose(r.scanner_origins, small_scan.cloud.scanner_origins, atol=1e-6)
    assert np.abs(r.world - small_scan.cloud.world).max() < 0.001


@pytest.mark.e2e
@pytest.mark.slow
def test_cli_synth_then_preprocess(tmp_path):
    out = tmp_path / "scene.laz"
    p = run_sss("scene", "synth", "--out", out, "--points", 60000, "--seed", 3, "--scanners", 2, check=True)
    assert "wrote 60000 points" in p.stdout
    truth = json.loads((tmp_path / "scene.truth.json").read_text())
    buildings = [o for o in truth["objects"] if o["kind"] == "building"]
    assert buildings and all(o["use"] and o["damage"] and o["levels"] for o in buildings)
    pre = tmp_path / "pre.las"
    p = run_sss("preprocess", out, "--out", pre, "--radius", "0.4", "--min-neighbours", "3", check=True)
    assert '"filter_radius": 0.4' in p.stdout and "with normals" in p.stdout
    r = read_cloud(pre)
    assert 0.8 * 60000 < len(r) <= 60000 and r.normals is not None
    assert np.allclose(np.linalg.norm(r.normals, axis=1), 1, atol=1e-4)
    assert r.processing["params"]["filter_radius"] == 0.4 and r.processing["stats"]["input_points"] == 60000
    assert "curvature" in r.extra and "planarity" in r.extra
    bad = run_sss("preprocess", tmp_path / "missing.las", "--out", pre)
    assert bad.returncode == 1 and "no such file" in bad.stderr


def test_surface_sample_is_uniform_by_area_and_labelled():
    scene = build_scene(0)
    a = surface_sample(scene, 200_000, seed=1)
    b = surface_sample(scene, 200_000, seed=1)
    assert np.array_equal(a.xyz, b.xyz)
    a.validate()
    # every point lies on its labelled triangle's object: ground points sit on the terrain
    g = a.classification == 2
    assert g.mean() > 0.3
    z = scene.ground_height(a.xyz[g, 0], a.xyz[g, 1])
    assert np.percentile(np.abs(a.xyz[g, 2] - z), 95) < 0.5
    # density per unit area is the same everywhere: counts in equal ground tiles agree
    xy = a.xyz[g, :2]
    h, _, _ = np.histogram2d(xy[:, 0], xy[:, 1], bins=6, range=[[0, scene.size], [0, scene.size]])
    flat = h[h > 0]
    assert flat.std() / flat.mean() < 0.5

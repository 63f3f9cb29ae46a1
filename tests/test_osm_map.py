"""The synthetic scene's own OpenStreetMap map: what the scene holds, drawn as a mapper would, with the
shifted, missing and phantom buildings its truth names; read by pyosmium and stored by `sss gis load`."""

import json

import numpy as np
import pyproj
import pytest
from conftest import run_sss

from extractors.synthetic import WORLD_OFFSET, build_scene
from extractors.synthetic.osm_map import OSM_TAGS_OF_USE, SCENE_CRS, scene_osm_map
from sss_kb.gis import load_osm, read_osm
from sss_kb.store import KnowledgeBase


@pytest.mark.parametrize("seed", [0, 3])
def test_the_map_draws_the_scene_but_for_what_its_truth_says(tmp_path, seed):
    scene = build_scene(seed, size=150.0)
    xml, truth = scene_osm_map(scene, seed=seed)
    path = tmp_path / "map.osm"
    path.write_bytes(xml)
    features = {f.element: f for f in read_osm(path)}
    buildings = {o.instance: o for o in scene.objects if o.kind == "building"}
    assert len(features) == len(buildings) - len(truth["missing"]) + len(truth["phantom"])
    assert set(truth["missing"]) <= set(buildings) and not set(truth["missing"]) & set(truth["buildings"])
    to_local = pyproj.Transformer.from_crs("EPSG:4326", SCENE_CRS, always_xy=True).transform
    shifted = 0
    for instance, drawn in truth["buildings"].items():
        o, f = buildings[int(instance)], features[f"way/{drawn['way']}"]
        ring = np.array([to_local(*map(float, xy.split())) for xy in f.wkt.split("(((")[1].split(")))")[0].split(",")])
        ring -= WORLD_OFFSET[:2]
        # the footprint as the scene has it, moved by the shift the truth records (to the centimetre)
        assert np.allclose(ring.min(axis=0), np.array(o.bbox_min[:2]) + drawn["shift"], atol=0.02)
        assert np.allclose(ring.max(axis=0), np.array(o.bbox_max[:2]) + drawn["shift"], atol=0.02)
        shifted += bool(any(drawn["shift"]))
        if any(drawn["shift"]):
            assert 1.0 <= np.hypot(*drawn["shift"]) <= 2.0
        assert f.tags["building"] == OSM_TAGS_OF_USE.get(o.use, {"building": "yes"})["building"]
        assert int(f.tags["building:levels"]) == o.levels
    assert shifted == 3
    for way in truth["phantom"]:   # on free ground: no object of the scene under it
        ring = np.array([to_local(*map(float, xy.split())) for xy in
                         features[f"way/{way}"].wkt.split("(((")[1].split(")))")[0].split(",")]) - WORLD_OFFSET[:2]
        lo, hi = ring.min(axis=0), ring.max(axis=0)
        assert not any(o.bbox_min[0] < hi[0] and o.bbox_max[0] > lo[0] and o.bbox_min[1] < hi[1]
                       and o.bbox_max[1] > lo[1] for o in scene.objects if o.kind != "ground")
    with KnowledgeBase() as kb:
        kb.ensure_ontology()
        report = load_osm(kb, path)
    assert report.buildings == len(features) and report.classes.get("SchoolBuilding", 0) == sum(
        o.use == "school" for i, o in buildings.items() if i not in truth["missing"])


def test_sss_scene_synth_writes_the_map_beside_the_scan(tmp_path):
    out = run_sss("scene", "synth", "--out", tmp_path / "s.laz", "--points", 20_000, "--size", 90,
                  "--scanners", 1, "--map", tmp_path / "s.osm", in_process=True)
    assert out.returncode == 0, out.stderr
    assert "3 shifted, 1 missing, 1 never built" in out.stdout
    truth = json.loads((tmp_path / "s.osm.truth.json").read_text())
    assert truth["crs"] == SCENE_CRS and len(read_osm(tmp_path / "s.osm")) == len(truth["buildings"]) + 1
    assert "objects" in json.loads((tmp_path / "s.truth.json").read_text())   # the scan's truth is its own

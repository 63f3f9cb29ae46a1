"""`sss plan`, ``POST /plan`` and ``GET /terrain`` on the demo's knowledge base: the terrain the demo's scan
stored, paths planned on it by a real `sss serve`, and the reasons when there is none."""

import json

import httpx
import numpy as np
import pytest
from conftest import run_sss, serve_sss, stop_server
from scipy import ndimage

from extractors.terrain import GROUND, TerrainGrid
from sss_kb.planning import RobotLimits, path_length, shortest_path, traversable
from sss_kb.site_demo import UAV, UGV


@pytest.fixture(scope="module")
def demo_kb(tmp_path_factory):
    data = tmp_path_factory.mktemp("kb")
    run_sss("demo", "--no-check", data=data, check=True)
    return data


@pytest.fixture(scope="module")
def server(demo_kb):
    base, proc = serve_sss(demo_kb)
    yield base
    stop_server(proc)


def far_ends(terrain: TerrainGrid, robot: RobotLimits | None = None):
    """Two cells of the largest 4-connected traversable region, far apart, and their centres."""
    free = traversable(terrain, robot)
    labels, n = ndimage.label(free)
    assert n > 0, "the demo's terrain has no traversable cell"
    biggest = np.argmax(np.bincount(labels.ravel())[1:]) + 1
    cells = np.argwhere(labels == biggest)
    a = cells[0]
    b = cells[np.argmax(np.hypot(*(cells - a).T))]
    return tuple(a), tuple(b), terrain.centre(*a), terrain.centre(*b)


def test_the_terrain_is_served_as_coverage_json_and_paths_are_planned_on_it(server):
    r = httpx.get(server + "/terrain")
    assert r.status_code == 200 and r.headers["content-type"] == "application/prs.coverage+json"
    coverage = r.json()
    assert coverage["type"] == "Coverage" and coverage["domain"]["domainType"] == "Grid"
    terrain = TerrainGrid.from_coverage(coverage)
    assert (terrain.classes == GROUND).sum() > 100 and terrain.crs
    a, b, start, goal = far_ends(terrain)
    best = path_length(shortest_path(traversable(terrain), a, b)) * terrain.cell
    lengths = {}
    for method in ("shortest", "diffusion"):
        r = httpx.post(server + "/plan", json={"from": start.tolist(), "to": goal.tolist(), "method": method})
        assert r.status_code == 200 and r.headers["content-type"] == "application/geo+json"
        feature = r.json()
        props = feature["properties"]
        assert props["found"] and props["method"] == method and props["robot"] is None
        line = np.array(feature["geometry"]["coordinates"])
        assert np.allclose(line[0], start) and np.allclose(line[-1], goal)
        cells = np.floor((line - terrain.origin) / terrain.cell).astype(int)[:, ::-1]
        assert (terrain.classes[cells[:, 0], cells[:, 1]] == GROUND).all()   # by label: ground only
        lengths[method] = props["cost_m"]
    assert lengths["shortest"] == pytest.approx(best, abs=1e-3)
    assert best <= lengths["diffusion"] <= 1.5 * best


def test_a_robot_of_the_knowledge_base_and_the_reasons_for_no_path(server):
    terrain = TerrainGrid.from_coverage(httpx.get(server + "/terrain").json())
    ugv = RobotLimits(18, length=0.8, width=0.6)   # as the demo's command post states it
    a, b, start, goal = far_ends(terrain, ugv)
    r = httpx.post(server + "/plan", json={"from": start.tolist(), "to": goal.tolist(), "robot": UGV})
    props = r.json()["properties"]
    assert props["found"] and props["robot"]["iri"] == UGV and props["robot"]["max_slope_deg"] == 18.0
    assert props["robot"]["length_m"] == 0.8 and props["robot"]["width_m"] == 0.6
    building = terrain.centre(*np.argwhere(terrain.classes == 1)[0])
    r = httpx.post(server + "/plan", json={"from": start.tolist(), "to": building.tolist()})
    assert r.status_code == 200
    feature = r.json()
    assert feature["geometry"] is None and not feature["properties"]["found"]
    assert feature["properties"]["reason"] == "the goal lies in a building cell"
    r = httpx.post(server + "/plan", json={"from": [0, 0], "to": goal.tolist()})
    assert "off the terrain grid" in r.json()["properties"]["reason"]
    for body, status, words in (({"from": start.tolist(), "to": goal.tolist(), "robot": UAV}, 400, "no sss:maxSlope"),
                                ({"from": start.tolist(), "to": goal.tolist(), "robot": "urn:x:nobody"}, 400,
                                 "knows no robot"),
                                ({"from": start.tolist(), "to": goal.tolist(), "robot": "not an iri"}, 400,
                                 "not an absolute IRI"),
                                ({"from": [1.0], "to": goal.tolist()}, 422, "from"),
                                ({"from": start.tolist(), "to": goal.tolist(), "max_slope": 95}, 422, "max_slope"),
                                ({"from": start.tolist(), "to": goal.tolist(), "footprint": [1, -1]}, 422,
                                 "negative"),
                                ({"from": start.tolist(), "to": goal.tolist(), "method": "astar"}, 422, "method"),
                                ({"from": start.tolist(), "to": goal.tolist(), "speed": 3}, 422, "speed")):
        r = httpx.post(server + "/plan", json=body)
        assert r.status_code == status and words in r.json()["error"], (body, r.text)
    r = httpx.post(server + "/plan", content=b'{"from": [NaN, 1], "to": [1, 2]}',
                   headers={"content-type": "application/json"})
    assert r.status_code == 422
    assert httpx.get(server + "/terrain", params={"scan": "urn:x:none"}).status_code == 400


def test_sss_plan_prints_the_path_or_the_reason(demo_kb, tmp_path):
    import shutil

    data = tmp_path / "kb"
    shutil.copytree(demo_kb, data)   # the server holds the module's knowledge base open
    from sss_kb.planning import site_terrain
    from sss_kb.store import open_knowledge_base

    with open_knowledge_base(data, None) as kb:
        terrain = site_terrain(kb)
    a, b, start, goal = far_ends(terrain)
    ends = ["--from", f"{start[0]},{start[1]}", "--to", f"{goal[0]},{goal[1]}"]
    out = run_sss("plan", *ends, "--method", "shortest", data=data, in_process=True)
    assert out.returncode == 0, out.stderr
    head, *rows = out.stdout.splitlines()
    assert head.startswith("shortest path:") and "by label alone" in head
    xy = np.array([[float(v) for v in row.split("\t")] for row in rows])
    assert np.allclose(xy[0], start) and np.allclose(xy[-1], goal)
    *_, ugv_start, ugv_goal = far_ends(terrain, RobotLimits(18, length=0.8, width=0.6))
    feature = json.loads(run_sss("plan", "--from", f"{ugv_start[0]},{ugv_start[1]}", "--to",
                                 f"{ugv_goal[0]},{ugv_goal[1]}", "--geojson", "--robot", UGV, data=data,
                                 in_process=True).stdout)
    assert feature["properties"]["found"] and feature["properties"]["robot"]["iri"] == UGV
    building = terrain.centre(*np.argwhere(terrain.classes == 1)[0])
    out = run_sss("plan", *ends[:2], "--to", f"{building[0]},{building[1]}", data=data, in_process=True)
    assert out.returncode == 1 and "no path: the goal lies in a building cell" in out.stderr
    out = run_sss("plan", "--from", "1,nan", "--to", "1,2", data=data, in_process=True)
    assert out.returncode == 2 and "--from must be 2 numbers" in out.stderr


def test_sss_space_tells_a_robot_what_is_around_it(demo_kb, tmp_path):
    import shutil

    data = tmp_path / "kb"
    shutil.copytree(demo_kb, data)
    out = run_sss("space", "--robot", UGV, data=data, in_process=True)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].startswith("data:ugv-1: 0.8 x 0.6 x 0.5 m at ") and "(from data:scan/" in lines[0]
    assert lines[2].startswith("nearest dangerous cell: ") and lines[3].startswith("nearest attention needed cell")
    found = json.loads(run_sss("space", "--robot", UGV, "--json", data=data, in_process=True).stdout)
    x, y, z = found["robot"]["at"]
    again = json.loads(run_sss("space", "--at", f"{x},{y},{z}", "--size", "0.8,0.6,0.5", "--json", data=data,
                               in_process=True).stdout)
    assert again["relations"] == found["relations"] and again["nearest"] == found["nearest"]
    out = run_sss("space", "--robot", UAV, data=data, in_process=True)
    assert out.returncode == 1 and "no scan says where" in out.stderr
    out = run_sss("space", data=data, in_process=True)
    assert out.returncode == 1 and "give a position" in out.stderr


def test_sss_figures_draws_the_papers_figures_6_to_8(demo_kb, tmp_path):
    import shutil

    from PIL import Image

    from sss_kb.objects import space_at
    from sss_kb.planning.figures import _latest_cells, _verge
    from sss_kb.store import open_knowledge_base

    data = tmp_path / "kb"
    shutil.copytree(demo_kb, data)
    out = run_sss("figures", tmp_path / "figs", data=data, in_process=True)
    assert out.returncode == 0, out.stderr
    for name in ("traversability.png", "slopes.png", "space_uav.png"):
        image = Image.open(tmp_path / "figs" / name)
        assert image.format == "PNG" and image.size[0] > 600 and len(set(image.getdata())) > 20
    # the UAV of figure 8 is put on the verge of two free, an attention-needed and a dangerous cell
    with open_knowledge_base(data, None) as kb:
        cells = _latest_cells(kb)
        found = space_at(kb, *_verge(cells), size=(1, 1, 1))
    touched = sorted(cells[r["object"]][0] for r in found["relations"] if r["object"] in cells)
    assert touched == ["AttentionNeeded", "Dangerous", "Free", "Free"]


def test_a_path_in_wgs84_on_a_site_whose_scan_has_a_crs(tmp_path):
    import pyproj

    from extractors.model import SemanticModel
    from extractors.terrain import terrain_grid
    from sss_kb.ingest import ingest_model
    from sss_kb.store import KnowledgeBase

    x0, y0 = 652_000.0, 6_862_000.0   # Lambert-93, in Paris
    xy = np.mgrid[0:40:0.25, 0:20:0.25].reshape(2, -1).T + [x0, y0]
    terrain = terrain_grid(np.c_[xy, np.full(len(xy), 35.0)], np.full(len(xy), 2))
    model = SemanticModel(source="paris.las", crs_wkt=pyproj.CRS.from_epsg(2154).to_wkt(), terrain=terrain.coverage())
    with KnowledgeBase(tmp_path / "kb") as kb:
        kb.ensure_ontology()
        ingest_model(kb, model, time="2026-01-01T10:00:00Z")
    base, proc = serve_sss(tmp_path / "kb")
    try:
        to_wgs84 = pyproj.Transformer.from_crs(2154, 4326, always_xy=True).transform
        ends = [to_wgs84(x0 + 2.5, y0 + 2.5), to_wgs84(x0 + 37.5, y0 + 2.5)]
        r = httpx.post(base + "/plan", json={"from": list(ends[0]), "to": list(ends[1]), "lonlat": True,
                                             "method": "shortest"})
        feature = r.json()
        assert r.status_code == 200 and feature["properties"]["found"], r.text
        line = np.array(feature["geometry"]["coordinates"])
        assert np.allclose(line[0], ends[0], atol=1e-7) and np.allclose(line[-1], ends[1], atol=1e-7)
        assert 2.3 < line[:, 0].min() and line[:, 1].max() < 48.9   # degrees, not metres
        assert feature["properties"]["length_m"] == pytest.approx(35.0, abs=0.01)
        metres = httpx.post(base + "/plan", json={"from": [x0 + 2.5, y0 + 2.5], "to": [x0 + 37.5, y0 + 2.5],
                                                  "method": "shortest"}).json()
        assert metres["properties"]["length_m"] == feature["properties"]["length_m"]
    finally:
        stop_server(proc)
    # a site with no CRS has no place in WGS 84
    with KnowledgeBase(tmp_path / "local") as kb:
        kb.ensure_ontology()
        ingest_model(kb, SemanticModel(source="here.las", terrain=terrain.coverage()), time="2026-01-01T10:00:00Z")
    base, proc = serve_sss(tmp_path / "local")
    try:
        r = httpx.post(base + "/plan", json={"from": [2.35, 48.85], "to": [2.36, 48.85], "lonlat": True})
        assert r.status_code == 400 and "no CRS" in r.json()["error"]
    finally:
        stop_server(proc)

"""REST views for USAR tools: the ingested site's objects, one object's facts and provenance, GeoJSON
for a GIS, RCC8 relations and the space at a point; against a real `sss serve` on an ingested scan."""

import copy

import httpx
import numpy as np
import pyproj
import pytest
from conftest import serve_sss, stop_server
from hypothesis import given, settings
from hypothesis import strategies as st

from extractors.model import SemanticModel, SemanticObject
from extractors.pointcloud import ASPRS_BUILDING
from sss_kb.ingest import ingest_model
from sss_kb.objects import LOCAL_CRS, list_objects, objects_geojson
from sss_kb.rules import run_rules
from sss_kb.store import KnowledgeBase, KnowledgeBaseError

TIME = "2026-05-04T09:30:00Z"
OSM_DAMAGE = {"NoDamage": "intact", "LightDamage": "damaged", "MediumDamage": "damaged", "HeavyDamage": "damaged",
              "Collapsed": "destroyed"}   # the levels' sss:osmDamageState in the ontology
ROBOT = "https://w3id.org/sss/data/ugv-7"
SCANNER = "https://w3id.org/sss/data/ugv-7-scanner"


@pytest.fixture(scope="module")
def site(small_extraction, tmp_path_factory):
    """A knowledge base on disk holding one extracted scan and the rules' facts, served by sss serve."""
    model = copy.deepcopy(small_extraction.model)
    data = tmp_path_factory.mktemp("site")
    kb = KnowledgeBase(data)
    kb.ensure_ontology()
    report = ingest_model(kb, model, time=TIME, robot=ROBOT, scanner=SCANNER)
    run_rules(kb)
    kb.close()
    base, proc = serve_sss(data)
    yield base, model, report
    stop_server(proc)


def get(base, path, **params):
    r = httpx.get(base + path, params=params, timeout=30)
    assert r.status_code == 200, r.text
    return r.json()


@pytest.mark.e2e
def test_objects_are_the_sites_individuals_filtered_by_class_and_box(site):
    base, model, report = site
    everything = get(base, "/objects")
    identities = set(report.identities.values())
    assert everything["count"] == len(identities) == len(everything["objects"])
    assert {o["iri"] for o in everything["objects"]} == identities
    buildings = get(base, "/objects", area="building")["objects"]
    expected = {report.identities[o.id] for o in model.objects if o.area_class == "building"}
    assert {o["iri"] for o in buildings} == expected and all(o["kind"] == "building" for o in buildings)
    for o in buildings:
        assert o["id"] and o["footprint"].startswith(f"<{LOCAL_CRS}> POLYGON((") and o["points"] > 0
        assert all(a <= b for a, b in zip(o["bbox_min"], o["bbox_max"], strict=True))
    # a box filter keeps exactly the objects whose box overlaps it
    x0, y0 = buildings[0]["bbox_min"][:2]
    box = (x0 - 5, y0 - 5, x0 + 15, y0 + 15)
    inside = get(base, "/objects", bbox=",".join(map(str, box)))["objects"]
    overlapping = {o["iri"] for o in everything["objects"] if o["bbox_max"][0] >= box[0] and o["bbox_min"][0] <= box[2]
                   and o["bbox_max"][1] >= box[1] and o["bbox_min"][1] <= box[3]}
    assert {o["iri"] for o in inside} == overlapping and buildings[0]["iri"] in overlapping
    assert get(base, "/objects", limit=2)["count"] == 2


@pytest.mark.e2e
def test_damage_and_victim_filters_and_bad_filters(site):
    base, model, report = site
    buildings = get(base, "/objects", area="building")["objects"]
    levels = {o["estimated_damage"] for o in buildings if o["estimated_damage"]}
    assert levels, "the scan's buildings have a damage estimate"
    for level in levels:
        got = get(base, "/objects", damage=level.lower())["objects"]
        assert {o["iri"] for o in got} == {o["iri"] for o in buildings
                                           if (o["damage"] or o["estimated_damage"]) == level}
    for r, word in ((httpx.get(base + "/objects", params={"area": "bridge"}), "area class"),
                    (httpx.get(base + "/objects", params={"damage": "Flattened"}), "damage level"),
                    (httpx.get(base + "/objects", params={"bbox": "1,2,3"}), "bbox"),
                    (httpx.get(base + "/objects", params={"bbox": "5,0,1,1"}), "min <= max"),
                    (httpx.get(base + "/objects", params={"limit": 0}), "limit")):
        assert r.status_code in (400, 422) and word in r.json()["error"], r.text


@pytest.mark.e2e
def test_one_object_has_its_facts_relations_and_provenance(site):
    base, model, report = site
    building = get(base, "/objects", area="building")["objects"][0]
    detail = get(base, f"/objects/{building['id']}")
    assert detail["iri"] == building["iri"]
    predicates = {f["predicate"] for f in detail["facts"]}
    assert "http://www.w3.org/1999/02/22-rdf-syntax-ns#type" in predicates
    assert "https://w3id.org/sss/ontology#hasBoundingBox" in predicates
    assert {f["graph"] for f in detail["facts"]} >= {"https://w3id.org/sss/graph/site", report.graph}
    assert detail["relations"] and all(r["relation"] in ("EC", "PO", "EQ", "TPP", "TPPi", "NTPP", "NTPPi")
                                       for r in detail["relations"])
    assert get(base, "/relations", subject=building["iri"]) == sorted(
        detail["relations"], key=lambda r: (r["relation"], r["object"]))
    (obs,) = detail["observations"]
    assert obs["scan"] == report.scan and obs["robot"] == ROBOT and obs["scanner"] == SCANNER
    assert obs["time"].startswith("2026-05-04T09:30:00")
    passable = [f for f in detail["inferred"] if f["predicate"].endswith("#ugvPassable")]
    assert passable and passable[0]["rule"].endswith("#ugv-passability") and passable[0]["object"] == "false"
    # what is not there, and what is not an id
    assert httpx.get(base + "/objects/building/nowhere").status_code == 404
    r = httpx.get(base + "/objects/building/%2E%2E/etc")
    assert r.status_code in (400, 404) and "error" in r.json()


@pytest.mark.e2e
def test_geojson_of_a_scan_without_crs_is_the_local_frame(site):
    base, model, report = site
    r = httpx.get(base + "/objects.geojson", params={"area": "building"})
    assert r.status_code == 200 and r.headers["content-type"] == "application/geo+json"
    doc = r.json()
    buildings = get(base, "/objects", area="building")["objects"]
    assert doc["type"] == "FeatureCollection" and doc["sss:crs"] == LOCAL_CRS
    assert len(doc["features"]) == len(buildings)
    by_iri = {o["iri"]: o for o in buildings}
    for f in doc["features"]:
        ring = f["geometry"]["coordinates"][0]
        o = by_iri[f["id"]]
        assert f["geometry"]["type"] == "Polygon" and ring[0] == ring[-1]
        assert all(o["bbox_min"][0] - 1 <= x <= o["bbox_max"][0] + 1 for x, _ in ring)
        assert f["properties"]["kind"] == "building" and f["properties"]["height"] > 0
        # the HDM/OSM tags QGIS and the HOT tools read: the building, and the damage the scan (or a rule) gave
        osm = f["properties"]["osm"]
        level = f["properties"]["damage"] or f["properties"]["estimated_damage"]
        assert osm["building"] == "yes"
        if level:
            assert osm["damage"] == OSM_DAMAGE[level]
            assert (osm.get("building:condition") == "ruins") == (level == "Collapsed")
        else:
            assert "damage" not in osm
    assert {f["properties"]["osm"].get("damage") for f in doc["features"]} >= {"intact", "damaged"}


@pytest.mark.e2e
def test_space_at_a_point_and_a_robot_box_there(site):
    base, model, report = site
    cell = next(c for c in model.space_cells if c.status == "dangerous")
    centre = [(a + b) / 2 for a, b in zip(cell.bbox_min, cell.bbox_max, strict=True)]
    found = get(base, "/space", x=centre[0], y=centre[1], z=centre[2])
    assert [c["status"] for c in found["cells"]] == ["Dangerous"]
    assert found["cells"][0]["scan"] == report.scan and found["relations"] is None
    with_box = get(base, "/space", x=centre[0], y=centre[1], z=cell.bbox_min[2] + 0.01, size="0.4,0.4,0.3")
    related = {r["object"]: r["relation"] for r in with_box["relations"]}
    assert related[found["cells"][0]["cell"]] in ("NTPP", "TPP")   # a small box inside its cell
    assert httpx.get(base + "/space", params={"x": 0, "y": 0, "z": "nan"}).status_code == 400
    assert httpx.get(base + "/space", params={"x": 0, "y": 0, "z": 0, "size": "1,1"}).status_code == 400


def test_geojson_reprojects_a_scan_in_a_crs_to_wgs84():
    """A building in Lambert-93 (EPSG:2154) near Paris comes out in longitude and latitude."""
    kb = KnowledgeBase()
    kb.ensure_ontology()
    x, y = 652_000.0, 6_862_000.0
    hut = SemanticObject(id=0, area_class="building", bbox_min=[x, y, 30], bbox_max=[x + 10, y + 8, 36], points=800,
                         centroid=[x + 5, y + 4, 33])
    ingest_model(kb, SemanticModel(source="paris.laz", objects=[hut], crs_wkt=pyproj.CRS.from_epsg(2154).to_wkt()),
                 time=TIME)
    (feature,) = objects_geojson(kb)["features"]
    lon, lat = pyproj.Transformer.from_crs(2154, 4326, always_xy=True).transform(x, y)
    ring = feature["geometry"]["coordinates"][0]
    assert abs(ring[0][0] - lon) < 1e-9 and abs(ring[0][1] - lat) < 1e-9
    assert 2.0 < lon < 2.6 and 48.7 < lat < 49.0
    assert "sss:crs" not in objects_geojson(kb)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.floats(-50, 50), st.floats(-50, 50), st.floats(0.5, 10), st.floats(0.5, 10)),
                min_size=1, max_size=6),
       st.tuples(st.floats(-60, 60), st.floats(-60, 60), st.floats(0, 40), st.floats(0, 40)))
def test_a_box_filter_returns_exactly_the_overlapping_objects(boxes, query):
    kb = KnowledgeBase()
    objs = [SemanticObject(id=i, area_class="other", bbox_min=[x, y, 0], bbox_max=[x + w, y + d, 2], points=100,
                           centroid=[x + w / 2, y + d / 2, 1]) for i, (x, y, w, d) in enumerate(boxes)]
    ingest_model(kb, SemanticModel(source="boxes.las", objects=objs), time=TIME)
    everything = list_objects(kb)
    qx, qy, qw, qd = query
    rect = (qx, qy, qx + qw, qy + qd)
    got = {o["iri"] for o in list_objects(kb, bbox=rect)}
    want = {o["iri"] for o in everything if o["bbox_max"][0] >= rect[0] and o["bbox_min"][0] <= rect[2]
            and o["bbox_max"][1] >= rect[1] and o["bbox_min"][1] <= rect[3]}
    assert got == want


def test_bad_filters_name_the_problem():
    kb = KnowledgeBase()
    with pytest.raises(KnowledgeBaseError, match="use one of ground, building, vegetation, other"):
        list_objects(kb, area="road")
    with pytest.raises(KnowledgeBaseError, match="victim probability"):
        list_objects(kb, victim="many")
    with pytest.raises(KnowledgeBaseError, match="bbox"):
        list_objects(kb, bbox=(0, 0, float("nan"), 1))


def _edges(model, wanted=("attention_needed", "dangerous", "free", "free")):
    """Each edge of the space grid whose four cells have the statuses ``wanted``: (axis, the four cells)."""
    cells = {tuple(c.index): c for c in model.space_cells}
    found = []
    for index in cells:
        for axis in range(3):
            a, b = (d for d in range(3) if d != axis)
            four = []
            for da in (0, 1):
                for db in (0, 1):
                    k = list(index)
                    k[a] += da
                    k[b] += db
                    four.append(cells.get(tuple(k)))
            if all(four) and sorted(c.status for c in four) == sorted(wanted):
                found.append((axis, four))
    return found


@pytest.mark.e2e
def test_the_papers_uav_on_the_verge_of_free_attention_needed_and_dangerous_cells(site):
    """Fig. 8 on the extracted scan: a 1 m UAV on an edge of the grid, between two free cells, one that
    needs attention and one that is dangerous, is told exactly those four, and that both kinds are at 0 m."""
    base, model, report = site
    edges = _edges(model)
    assert edges, "the extracted scan has no edge between two free, an attention-needed and a dangerous cell"
    for _axis, four in edges[:3]:
        lo = [max(c.bbox_min[d] for c in four) for d in range(3)]
        hi = [min(c.bbox_max[d] for c in four) for d in range(3)]
        centre = [(a + b) / 2 for a, b in zip(lo, hi, strict=True)]   # the middle of the shared edge
        found = get(base, "/space", x=centre[0], y=centre[1], z=centre[2] - 0.5, size="1,1,1")
        cells = {f"{report.scan}/cell-{'-'.join(map(str, c.index))}": c.status for c in four}
        touched = {r["object"]: r["relation"] for r in found["relations"] if "/cell-" in r["object"]}
        assert touched == {iri: "PO" for iri in cells}
        statuses = {"Free": "free", "Dangerous": "dangerous", "AttentionNeeded": "attention_needed"}
        point = found["point"]   # the box stands on it, half a metre under the edge's middle
        assert sorted(statuses[c["status"]] for c in found["cells"]) == sorted(
            c.status for c in model.space_cells if all(a <= v <= b for a, v, b in zip(c.bbox_min, point, c.bbox_max,
                                                                                    strict=True)))
        for status in ("dangerous", "attention_needed"):
            near = found["nearest"][status]
            assert near["distance_m"] == 0 and cells[near["cell"]] == status


def _box_distance(lo, hi, cell):
    gap = [max(0.0, cell.bbox_min[d] - hi[d], lo[d] - cell.bbox_max[d]) for d in range(3)]
    return sum(g * g for g in gap) ** 0.5


@pytest.mark.e2e
@settings(max_examples=12, deadline=None)
@given(st.floats(0, 1), st.floats(0, 1), st.floats(0, 1))
def test_the_nearest_dangerous_and_attention_needed_cells_are_the_nearest_in_the_model(site, u, v, w):
    base, model, report = site
    lo = [min(c.bbox_min[d] for c in model.space_cells) for d in range(3)]
    hi = [max(c.bbox_max[d] for c in model.space_cells) for d in range(3)]
    at = [a + t * (b - a) for a, b, t in zip(lo, hi, (u, v, w), strict=True)]
    found = get(base, "/space", x=at[0], y=at[1], z=at[2], size="0.8,0.6,0.5")
    box_lo, box_hi = found["robot_box"]["bbox_min"], found["robot_box"]["bbox_max"]
    for status in ("dangerous", "attention_needed"):
        best = min(_box_distance(box_lo, box_hi, c) for c in model.space_cells if c.status == status)
        assert found["nearest"][status]["distance_m"] == pytest.approx(best, abs=1e-3)


@pytest.mark.e2e
def test_a_robots_box_comes_from_the_knowledge_base(site):
    from conftest import TOKEN

    base, model, report = site
    r = httpx.get(base + "/space", params={"robot": ROBOT})
    assert r.status_code == 400 and "no footprint" in r.json()["error"]
    facts = (f"<{ROBOT}> <https://w3id.org/sss/ontology#hasFootprint> <{ROBOT}-footprint> ; "
             f"<https://w3id.org/sss/ontology#robotHeight> 0.5 . <{ROBOT}-footprint> "
             f"<https://w3id.org/sss/ontology#footprintLength> 0.8 ; "
             f"<https://w3id.org/sss/ontology#footprintWidth> 0.6 .")
    put = httpx.put(base + "/store", params={"graph": "https://w3id.org/sss/graph/ingest/fleet"}, content=facts,
                    headers={"content-type": "text/turtle", "authorization": f"Bearer {TOKEN}"})
    assert put.status_code in (201, 204), put.text
    found = get(base, "/space", robot=ROBOT)
    last = model.scanner_origins[-1]
    assert found["robot"]["pose_from"] == report.scan and found["robot"]["size"] == [0.8, 0.6, 0.5]
    assert found["robot"]["at"] == pytest.approx([last[0], last[1], last[2] - 0.5])
    assert found["robot_box"]["bbox_max"][2] == pytest.approx(last[2])   # the scanner on the robot's top
    given_at = get(base, "/space", robot=ROBOT, x=last[0], y=last[1], z=0)
    assert given_at["robot"]["pose_from"] is None and given_at["robot_box"]["bbox_min"][2] == 0
    assert httpx.get(base + "/space", params={"x": 1, "y": 2}).status_code == 400
    assert httpx.get(base + "/space").status_code == 400
    assert httpx.get(base + "/space", params={"robot": "no iri"}).status_code == 400


@pytest.mark.e2e
def test_a_uav_at_the_cable_is_in_a_cell_that_needs_attention_beside_a_dangerous_one(site, small_scan):
    """The paper's cable between two buildings: the cell it hangs in needs attention, and the dangerous
    cell of a building is a few metres from a UAV beside it."""
    base, model, report = site
    cable = next(o for o in small_scan.scene.objects if o.kind == "cable")
    middle = (np.asarray(cable.bbox_min) + np.asarray(cable.bbox_max)) / 2 + small_scan.cloud.offset
    found = get(base, "/space", x=middle[0], y=middle[1], z=middle[2] - 0.5, size="1,1,1")
    assert [c["status"] for c in found["cells"]] == ["AttentionNeeded"]
    held = small_scan.cloud.xyz[np.asarray(small_scan.cloud.instance) == cable.instance] + small_scan.cloud.offset
    cell = found["cells"][0]
    assert held.size and all(((held >= cell["bbox_min"]) & (held <= cell["bbox_max"])).all(axis=1))
    near = found["nearest"]
    assert near["attention_needed"]["distance_m"] == 0 and near["dangerous"]["distance_m"] < 5
    # the dangerous cell is a building's: most of the points in it are building points, by the scene's truth
    danger = next(c for c in model.space_cells if near["dangerous"]["cell"].endswith(
        "/cell-" + "-".join(map(str, c.index))))
    world = small_scan.cloud.xyz + small_scan.cloud.offset
    inside = ((world >= danger.bbox_min) & (world < danger.bbox_max)).all(axis=1)
    truth = np.asarray(small_scan.cloud.classification)[inside]
    assert inside.sum() == danger.points and (truth == ASPRS_BUILDING).mean() > 0.5

"""A scan into the knowledge base: its individuals, their geometry, one graph per scan, all or nothing."""

import copy
import dataclasses
import signal
import subprocess
import time

import pytest
from conftest import BIN, SHARED_DATA, needs_data, run_sss

from extractors.model import SemanticModel, SemanticObject, SpaceCell
from sss_kb.consistency import check_rcc8
from sss_kb.ingest import ingest_file, ingest_model
from sss_kb.mapping import AREA_INDIVIDUAL, CLASS_OF_AREA, LOCAL_CRS, crs_iri, footprint_wkt, map_model
from sss_kb.store import KnowledgeBase, KnowledgeBaseError
from sss_kb.vocab import SITE_GRAPH, SPARQL_PREFIXES

TIME = "2026-05-04T09:30:00Z"


@pytest.fixture(scope="module")
def small_model(small_extraction):
    return copy.deepcopy(small_extraction.model)


def corner(model) -> SemanticModel:
    """A corner of a scan: every kind of individual and relation, few enough for HermiT and pySHACL to be quick."""
    return SemanticModel(source=model.source, objects=model.objects[:12], space_cells=model.space_cells[:30],
                         crs_wkt=model.crs_wkt, scanner_origins=model.scanner_origins)


def rows(kb, query):
    return [[t.value if t is not None else None for t in row] for row in kb.query(SPARQL_PREFIXES + query)]


def test_every_object_is_observed_with_its_numbers_by_an_individual_of_its_class(small_model, new_kb):
    kb = new_kb
    kb.ensure_ontology()
    report = ingest_model(kb, small_model, time=TIME, robot="https://w3id.org/sss/data/ugv-1",
                          scanner="https://w3id.org/sss/data/scanner-1")
    assert report.counts["objects"] == small_model.counts()["objects"]
    got = rows(kb, """SELECT ?obs ?o ?cls ?area ?n ?x0 ?y0 ?z0 ?x1 ?y1 ?z1 ?cx ?cy ?cz ?wkt ?scan WHERE {
        ?obs a sss:ObjectObservation ; sosa:hasFeatureOfInterest ?o ; sss:extractedFrom ?scan ; sss:pointCount ?n ;
           sss:hasBoundingBox [ a sss:BoundingBox ; sss:minX ?x0 ; sss:minY ?y0 ; sss:minZ ?z0 ;
                                sss:maxX ?x1 ; sss:maxY ?y1 ; sss:maxZ ?z1 ] ;
           sss:hasCentroid [ a sss:Point3D ; sss:x ?cx ; sss:y ?cy ; sss:z ?cz ] ;
           geo:hasGeometry [ a geo:Geometry ; geo:asWKT ?wkt ] .
        ?o a ?cls ; sss:hasAreaClass ?area ; sss:extractedFrom ?scan .
        ?scan a sss:Scan ; sss:scanTime ?t ; sss:scannedBy data:scanner-1 .
        data:ugv-1 sss:carriesScanner data:scanner-1 .
        FILTER (?cls IN (sss:Ground, sss:Building, sss:Vegetation, sss:OtherObject)) }""")
    assert len(got) == len(small_model.objects)
    by_iri = {r[0]: r for r in got}
    for obj in small_model.objects:
        r = by_iri[f"{report.scan}/object-{obj.id}"]
        assert r[1] == report.identities[obj.id]
        assert r[2].endswith("#" + CLASS_OF_AREA[obj.area_class])
        assert r[3].endswith("#" + AREA_INDIVIDUAL[obj.area_class])
        assert int(r[4]) == obj.points
        assert [float(v) for v in r[5:11]] == [*obj.bbox_min, *obj.bbox_max]
        assert [float(v) for v in r[11:14]] == list(obj.centroid)
        assert r[14].startswith(f"<{LOCAL_CRS}> POLYGON((")
        assert r[15] == report.scan
    # an individual is its observations together: a piece cut off by the segmentation lies inside its box
    site = rows(kb, """SELECT ?o ?n ?x0 ?x1 ?latest WHERE { GRAPH <https://w3id.org/sss/graph/site> {
        ?o sss:pointCount ?n ; sss:latestObservation ?latest ;
           sss:hasBoundingBox [ sss:minX ?x0 ; sss:maxX ?x1 ] } }""")
    assert {r[0] for r in site} == set(report.identities.values())
    for iri, n, x0, x1, latest in site:
        parts = [o for o in small_model.objects if report.identities[o.id] == iri]
        assert int(n) == sum(o.points for o in parts)
        assert float(x0) == min(o.bbox_min[0] for o in parts) and float(x1) == max(o.bbox_max[0] for o in parts)
        assert latest == f"{report.scan}/object-{max(parts, key=lambda o: o.points).id}"


def polygon(wkt):
    ring = wkt.split("((")[1].rstrip(")")
    return [tuple(map(float, p.split())) for p in ring.split(", ")]


def test_footprints_are_the_oriented_boxes_seen_from_above(small_model):
    for obj in small_model.objects:
        pts = polygon(footprint_wkt(obj))
        assert len(pts) == 5 and pts[0] == pts[-1]
        area = 0.5 * sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(pts, pts[1:], strict=False))
        # counter-clockwise, with the oriented box's area (coordinates written to the millimetre)
        assert area == pytest.approx(4 * obj.obb_half[0] * obj.obb_half[1], rel=1e-3, abs=0.01)
        assert area > -1e-9
        # the oriented box holds the object's points, so it reaches every side of the axis-aligned box
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        assert min(xs) <= obj.bbox_min[0] + 0.01 and max(xs) >= obj.bbox_max[0] - 0.01
        assert min(ys) <= obj.bbox_min[1] + 0.01 and max(ys) >= obj.bbox_max[1] - 0.01


def test_a_box_without_orientation_gives_its_own_outline():
    car = SemanticObject(id=3, area_class="other", bbox_min=[1, 2, 0], bbox_max=[5, 4, 1.5], points=900,
                         centroid=[3, 3, 0.7])
    assert footprint_wkt(car, "http://www.opengis.net/def/crs/EPSG/0/2154") == (
        "<http://www.opengis.net/def/crs/EPSG/0/2154> POLYGON((1 2, 5 2, 5 4, 1 4, 1 2))")
    turned = SemanticObject(id=4, area_class="other", bbox_min=[-1, -1, 0], bbox_max=[1, 1, 1], points=9,
                            centroid=[0, 0, 0], obb_centre=[0, 0, 0.5], obb_half=[2, 1, 0.5], obb_yaw_deg=90.0)
    assert polygon(footprint_wkt(turned))[:4] == [(1, -2), (1, 2), (-1, 2), (-1, -2)]


@needs_data
@pytest.mark.parametrize("name, iri", [
    ("ign_lidarhd_77055_627760.laz", "http://www.opengis.net/def/crs/EPSG/0/2154"),
    ("lone-star.copc.laz", "http://www.opengis.net/def/crs/EPSG/0/4978"),
    ("sample_c.las", LOCAL_CRS),
])
def test_the_crs_of_real_scans_goes_into_the_wkt(name, iri):
    from extractors.io import read_cloud

    assert crs_iri(read_cloud(SHARED_DATA / name).crs_wkt) == iri


@needs_data
def test_a_crs_without_an_authority_gets_its_own_iri_and_its_wkt_is_recorded():
    from extractors.io import read_cloud

    wkt = read_cloud(SHARED_DATA / "autzen_trim.laz").crs_wkt
    iri = crs_iri(wkt)
    assert iri.startswith("https://w3id.org/sss/crs/wkt/") and crs_iri(wkt) == iri
    model = SemanticModel(source="autzen", crs_wkt=wkt, objects=[
        SemanticObject(id=0, area_class="ground", bbox_min=[0, 0, 0], bbox_max=[1, 1, 0.1], points=10,
                       centroid=[0.5, 0.5, 0])])
    quads = map_model(model, time=TIME).quads
    assert any(q.subject.value == iri and q.object.value == wkt for q in quads)
    assert any(q.object.value.startswith(f"<{iri}> POLYGON") for q in quads)


def test_cells_carry_their_status_and_the_relations_are_consistent(small_model, new_kb):
    kb = new_kb
    report = ingest_model(kb, small_model, time=TIME)
    statuses = dict(rows(kb, """SELECT ?s (COUNT(?c) AS ?n) WHERE { ?c a sss:SpaceCell ; sss:hasSpaceStatus ?st .
        BIND (STRAFTER(STR(?st), "#") AS ?s) } GROUP BY ?s"""))
    names = {"free": "Free", "dangerous": "Dangerous", "attention_needed": "AttentionNeeded", "unknown": "Unknown"}
    want = {names[k]: str(v) for k, v in small_model.counts()["space_cells"].items() if v}
    assert statuses == want
    assert report.counts["relations"] > 0
    assert check_rcc8(kb, implied_dc=True).consistent


def triples(kb, graph):
    """The graph's triples, the ingest's PROV-O record (which holds times) left out."""
    return {tuple(t.value for t in r) for r in kb.query(
        f"SELECT ?s ?p ?o WHERE {{ GRAPH <{graph}> {{ ?s ?p ?o FILTER (!STRSTARTS(STR(?s), '{graph}')) "
        "FILTER (!STRSTARTS(STR(?p), 'http://www.w3.org/ns/prov#')) } }", union=False)}


def test_the_same_scan_twice_is_one_graph_with_the_same_individuals(small_model, tmp_path):
    kb = KnowledgeBase(tmp_path / "kb")
    first = ingest_model(kb, small_model, time=TIME)
    before = triples(kb, first.graph)
    again = ingest_model(kb, SemanticModel.from_json(small_model.to_json()), time=TIME)
    assert (again.graph, again.scan, again.replaced, first.replaced) == (first.graph, first.scan, True, False)
    assert triples(kb, again.graph) == before
    assert [i["g"] for i in kb.ingests()] == [first.graph]


def test_a_graph_holding_other_data_is_refused_and_kept(small_model, new_kb):
    kb = new_kb
    kb.update("INSERT DATA { GRAPH <urn:g:field-notes> { <urn:x> <urn:p> 'a victim heard' } }")
    with pytest.raises(KnowledgeBaseError, match="already holds data"):
        ingest_model(kb, small_model, time=TIME, graph="urn:g:field-notes")
    assert kb.graph_size("urn:g:field-notes") == 1


@pytest.mark.parametrize("bad, message", [("yesterday", "not an ISO 8601"), ("2026-05-04T09:30:00", "no time zone")])
def test_a_bad_scan_time_is_named(bad, message):
    with pytest.raises(ValueError, match=message):
        ingest_model(KnowledgeBase(), SemanticModel(source="x"), time=bad)


def test_a_model_file_with_several_stations_gives_their_poses(tmp_path, new_kb):
    cell = SpaceCell(index=[0, 0, 0], bbox_min=[0, 0, 0], bbox_max=[10, 10, 10], status="free", points=0, fill=0.0)
    path = tmp_path / "model.json"
    SemanticModel(source="scan.las", space_cells=[cell], scanner_origins=[[1, 2, 1.5], [8, 9, 1.5]]).to_json(path)
    kb = new_kb
    ingest_file(kb, path, time=TIME)
    poses = rows(kb, "SELECT ?x WHERE { ?s a sss:Scan ; sss:stationPose [ sss:x ?x ] } ORDER BY ?x")
    assert [float(r[0]) for r in poses] == [1.0, 8.0]


@pytest.mark.e2e
def test_sss_ingest_extracts_a_cloud_and_reports_what_it_added(tmp_path):
    from extractors.io import write_cloud
    from extractors.synthetic import synthetic_scan

    cloud = tmp_path / "scan.las"
    write_cloud(synthetic_scan(80_000, seed=0, size=60, scanners=1).cloud, cloud)
    out = run_sss("ingest", cloud, "--quiet", "--time", TIME, "--robot", "https://w3id.org/sss/data/ugv-1",
                  data=tmp_path / "kb", check=True).stdout
    assert "added scan <https://w3id.org/sss/data/scan/" in out
    assert "objects: ground" in out and "space cells: free" in out and "sss:Building" in out
    again = run_sss("ingest", cloud, "--quiet", "--time", TIME, data=tmp_path / "kb", check=True).stdout
    assert again.startswith("profile auto: terrestrial, since the file records 1 scanner position")
    assert "\nparameters:" in again and "\nreplaced scan" in again
    graphs = run_sss("kb", "graphs", data=tmp_path / "kb", check=True).stdout
    assert graphs.count("/graph/ingest/scan-") == 1
    bad = run_sss("ingest", cloud, "--time", "noon", data=tmp_path / "kb")
    assert bad.returncode == 1 and "not an ISO 8601" in bad.stderr and "objects:" not in bad.stdout


def big_model(n: int) -> SemanticModel:
    """n buildings in a row, each touching the next: a model whose store takes long enough to be killed in."""
    objs = [SemanticObject(id=i, area_class="building", bbox_min=[10.0 * i, 0, 0], bbox_max=[10.0 * i + 10, 8, 6],
                           points=500, centroid=[10.0 * i + 5, 4, 3]) for i in range(n)]
    return SemanticModel(source="row of houses", objects=objs)


def ingest_process(data, model):
    return subprocess.Popen([str(BIN / "sss"), "--data", str(data), "ingest", str(model), "--time", TIME],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.mark.e2e
@pytest.mark.slow
def test_an_ingest_killed_halfway_leaves_the_knowledge_base_as_it_was(tmp_path):
    model = tmp_path / "model.json"
    big_model(1_000).to_json(model)

    def prepared(path):
        with KnowledgeBase(path) as kb:   # the ontology already there, as in the runs that are killed
            kb.ensure_ontology()
            kb.update("INSERT DATA { GRAPH <urn:g:field-notes> { <urn:x> <urn:p> 'a victim heard' } }")
            return len(kb)

    # a whole run first, on a knowledge base like the one the killed runs see: its time, and its graph
    prepared(tmp_path / "whole")
    t0 = time.monotonic()
    assert ingest_process(tmp_path / "whole", model).wait() == 0
    whole = time.monotonic() - t0
    with KnowledgeBase(tmp_path / "whole") as kb:
        (graph,) = [i["g"] for i in kb.ingests()]
        size, site_size = kb.graph_size(graph), kb.graph_size(SITE_GRAPH)
    data = tmp_path / "kb"
    before = prepared(data)
    killed = 0
    # kills spread over the run, the last ones while the graph is being written; more than two, since a
    # run beside other work may be faster than the one timed
    for fraction in (0.25, 0.5, 0.75, 0.95):
        proc = ingest_process(data, model)
        time.sleep(fraction * whole)
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
            killed += 1
        proc.wait()
        with KnowledgeBase(data) as kb:
            assert kb.graph_size("urn:g:field-notes") == 1
            if kb.graph_size(graph):   # it committed before the kill: whole, then dropped for the next try
                assert kb.graph_size(graph) == size and kb.graph_size(SITE_GRAPH) == site_size
                kb.update(f"DROP GRAPH <{graph}> ; DROP GRAPH <{SITE_GRAPH}>")
            assert kb.graph_size(SITE_GRAPH) == 0   # the site graph only ever with its scan
            assert len(kb) == before, f"a kill at {fraction:.0%} of the run left part of its graph"
    assert killed >= 2


def lowered(model: SemanticModel, dz: float) -> SemanticModel:
    """The same site scanned again, every object dz metres lower."""
    return SemanticModel(source=model.source + ", rescanned", objects=[
        dataclasses.replace(o, bbox_max=[o.bbox_max[0], o.bbox_max[1], o.bbox_max[2] - dz]) for o in model.objects])


def store_lines(kb) -> dict[str, set[bytes]]:
    """Every graph of the store, staging ones included, as sets of N-Triples lines (no blank nodes here),
    the clock times of the ingests' PROV-O records left out."""
    import pyoxigraph as ox

    return {g.value: {line for line in kb.store.dump(format=ox.RdfFormat.N_TRIPLES, from_graph=g).splitlines()
                      if b"AtTime>" not in line} for g in kb.store.named_graphs()}


def test_a_rescan_replaces_the_site_graph_by_a_staged_move(tmp_path):
    model = big_model(50)
    with KnowledgeBase(tmp_path / "whole") as kb:
        ingest_model(kb, model, time=TIME)
        again = ingest_model(kb, lowered(model, 2.0), time="2026-05-04T11:30:00Z")
        assert again.site["matched"] == 50 and again.site["new"] == 0
        whole = store_lines(kb)
    assert not [g for g in whole if "/graph/staging/" in g]
    assert len(whole[SITE_GRAPH]) > 50 * 20
    heights = {float(line.split(b'"')[1]) for line in whole[SITE_GRAPH] if b"#maxZ>" in line}
    assert heights == {4.0}   # the site's boxes are the rescan's, the first scan's gone


def test_an_ingest_that_dies_after_its_commit_is_finished_by_the_next_open(tmp_path, monkeypatch):
    model = big_model(30)
    with KnowledgeBase(tmp_path / "whole") as kb:
        ingest_model(kb, model, time=TIME)
        ingest_model(kb, lowered(model, 2.0), time="2026-05-04T11:30:00Z")
        whole = store_lines(kb)
    with KnowledgeBase(tmp_path / "kb") as kb:
        ingest_model(kb, model, time=TIME)
        before = store_lines(kb)
        n_before = len(rows(kb, "SELECT * WHERE { ?s ?p ?o }"))
        site_before = rows(kb, f"SELECT ?z WHERE {{ GRAPH <{SITE_GRAPH}> {{ ?b sss:maxZ ?z }} }}")
        # the process dies between the load that commits the rescan and the update that moves it in place
        monkeypatch.setattr(KnowledgeBase, "_publish_staged", lambda self: None)
        ingest_model(kb, lowered(model, 2.0), time="2026-05-04T11:30:00Z")
        staged = store_lines(kb)
        assert [g for g in staged if "/graph/staging/" in g] and staged != before
        # readers see the site as it was, beside the new scan's graph: never the staging graphs
        assert not [g for g in kb.graphs() if "/graph/staging/" in g]
        assert rows(kb, f"SELECT ?z WHERE {{ GRAPH <{SITE_GRAPH}> {{ ?b sss:maxZ ?z }} }}") == site_before
        assert len(rows(kb, "SELECT * WHERE { GRAPH ?g { ?s ?p ?o } }")) == sum(map(kb.graph_size, kb.graphs()))
        assert len(kb.store) > sum(map(kb.graph_size, kb.graphs()))   # the staging graphs are there
        assert len(rows(kb, "SELECT * WHERE { ?s ?p ?o }")) > n_before
        monkeypatch.undo()
    with KnowledgeBase(tmp_path / "kb") as kb:   # the next open moves the staged graphs in place
        assert store_lines(kb) == whole


def test_the_report_says_what_was_added(small_model, new_kb):
    text = ingest_model(new_kb, small_model, time=TIME).text()
    lines = text.splitlines()
    assert lines[0].startswith("added scan <")
    counts = small_model.counts()
    assert lines[1] == "  objects: " + ", ".join(f"{k} {v}" for k, v in counts["objects"].items())
    assert lines[2] == "  space cells: " + ", ".join(f"{k} {v}" for k, v in counts["space_cells"].items())
    assert f"sss:SpaceCell {len(small_model.space_cells)}" in lines[4]


@pytest.mark.slow
def test_the_export_opens_offline_in_the_owl_api_and_is_consistent(small_model, tmp_path):
    import rdflib

    from sss_kb.demo import load_demo_scene
    from sss_kb.ontology import hermit_is_consistent, owl2_dl_violations

    kb = KnowledgeBase()
    load_demo_scene(kb)
    ingest_model(kb, corner(small_model), time=TIME, robot="https://w3id.org/sss/data/ugv-1",
                 scanner="https://w3id.org/sss/data/scanner-1")
    path = tmp_path / "site.owl"
    path.write_bytes(kb.export("owl"))
    g = rdflib.Graph().parse(path, format="xml")
    assert not list(g.triples((None, rdflib.OWL.imports, None))), "an import would need the network"
    assert owl2_dl_violations(path) == []
    assert hermit_is_consistent(g)


@pytest.mark.slow
def test_an_ingested_scan_conforms_to_the_shapes(small_model):
    from sss_kb.rules import validate

    kb = KnowledgeBase()
    report = ingest_model(kb, corner(small_model), time=TIME)
    assert validate(kb.data_graph()) == []
    # the shapes reach what was ingested: a cell given a second status is reported
    cell = f"{report.scan}/cell-" + "-".join(map(str, small_model.space_cells[0].index))
    kb.update(f"INSERT DATA {{ <{cell}> <https://w3id.org/sss/ontology#hasSpaceStatus> "
              "<https://w3id.org/sss/ontology#Free>, <https://w3id.org/sss/ontology#Dangerous> }")
    assert [v.focus for v in validate(kb.data_graph())] == [cell]


@pytest.mark.parametrize("source", ['C:\\scans\\site "north".las', "scan\twith\ncontrol.las", "Łódź-ściana.laz"])
def test_a_source_name_of_any_characters_reads_back_as_written(source, new_kb):
    """The mapping writes N-Triples text: quotes, backslashes, control characters and non-ASCII are escaped."""
    kb = new_kb
    hut = SemanticObject(id=0, area_class="building", bbox_min=[0, 0, 0], bbox_max=[6, 4, 3], points=800,
                         centroid=[3, 2, 1.5])
    report = ingest_model(kb, SemanticModel(source=source, objects=[hut]), time=TIME)
    found = rows(kb, f"SELECT ?src ?label WHERE {{ <{report.scan}> dcterms:source ?src ; rdfs:label ?label }}")
    name = source.replace("\\", "/").rsplit("/", 1)[-1]
    assert found == [[source, f"scan {name}"]]
    assert report.triples == len(map_model(SemanticModel(source=source, objects=[hut]), time=TIME).quads)


def test_a_robot_that_is_not_an_iri_is_refused_before_anything_is_written(new_kb):
    kb = new_kb
    hut = SemanticObject(id=0, area_class="building", bbox_min=[0, 0, 0], bbox_max=[6, 4, 3], points=800,
                         centroid=[3, 2, 1.5])
    with pytest.raises(ValueError, match="ugv 1"):
        ingest_model(kb, SemanticModel(source="a.las", objects=[hut]), time=TIME, robot="ugv 1")
    assert len(kb) == 0

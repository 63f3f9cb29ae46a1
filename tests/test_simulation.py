"""The semantic simulator: RCC8 transitions of moving boxes against real geometry follow the conceptual
neighbourhood, the events land in their own graph, and a collapse hypothesis is answered on a copy."""

import httpx
import numpy as np
import pytest
from conftest import TOKEN, run_sss, serve_sss, stop_server
from hypothesis import given, settings
from hypothesis import strategies as st

from extractors.model import SemanticModel, SemanticObject
from extractors.pointcloud import ASPRS_BUILDING, ASPRS_GROUND
from extractors.terrain import terrain_grid
from sss_kb.ingest import ingest_model
from sss_kb.qstrr.geometry import box_pair_relations
from sss_kb.qstrr.relations import NAMES
from sss_kb.simulation import Actor, neighbours, simulate
from sss_kb.simulation.run import SIMULATION_GRAPH_BASE, collapse_hypothesis, site_regions, store_run
from sss_kb.spatial_relations import Region, model_regions
from sss_kb.store import KnowledgeBase

NUMBER = {name: k for k, name in enumerate(NAMES)}


def check_history(result, actor, regions):
    """Per region: the events chain (each starts where the last ended), every step is between neighbours,
    and the relation after the last is the boxes' relation at the end."""
    by_region = {r.iri: r for r in regions}
    last = {}
    for e in result.events:
        assert e.before == last.get(e.region, "DC"), e
        assert neighbours(NUMBER[e.before], NUMBER[e.after]) or e.time_s == 0, e
        last[e.region] = e.after
    lo, hi = actor.box(actor.duration_s)
    for iri, region in by_region.items():
        truth = NAMES[box_pair_relations(lo[None], hi[None], np.array([region.bbox_min]), np.array([region.bbox_max]),
                                         eps=result.params["eps_m"])[0]]
        assert last.get(iri, "DC") == truth, (iri, last.get(iri), truth)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.05, 0.5), st.booleans())
def test_with_a_small_step_every_transition_is_between_rcc8_neighbours(seed, step, nested):
    rng = np.random.default_rng(seed)
    lo = rng.uniform(0, 30, (25, 3))
    hi = lo + rng.uniform(0.5, 12, (25, 3))
    if nested:   # boxes inside boxes, so that TPP and NTPP are passed through too
        lo[5:10], hi[5:10] = lo[:5] + 1, lo[:5] + 1 + rng.uniform(0.5, 3, (5, 3))
    regions = [Region(f"urn:x:r{k}", "object", tuple(a), tuple(b)) for k, (a, b) in enumerate(zip(lo, hi, strict=True))]
    path = rng.uniform(-5, 40, (4, 3))
    actor = Actor("urn:x:uav", tuple(rng.uniform(0.3, 3, 3)), path, virtual=True)
    result = simulate([actor], regions, step=step)
    assert not result.jumps
    check_history(result, actor, regions)


def test_too_large_a_step_jumps_and_the_bisection_finds_the_relations_between():
    cell = Region("urn:x:cell", "cell", (5.0, -5.0, 0.0), (15.0, 5.0, 10.0))
    probe = Actor("urn:x:probe", (1.0, 1.0, 1.0), np.array([[0.0, 0, 4], [20.0, 0, 4]]), virtual=True)
    coarse = simulate([probe], [cell], step=2.0, refine=False)
    assert [(e.before, e.after) for e in coarse.jumps] == [("DC", "NTPP"), ("NTPP", "DC")]
    fine = simulate([probe], [cell], step=2.0)
    assert not fine.jumps
    assert [e.after for e in fine.events] == ["EC", "PO", "TPP", "NTPP", "TPP", "PO", "EC", "DC"]
    assert [e.phase for e in fine.events] == ["begin"] + ["persist"] * 6 + ["end"]
    # the bisection puts each transition where the boxes change relation: the box's front face reaches the
    # cell at 4.5 s, its back face passes the cell's at 5.5 s: each within eps and the finest step
    near = 0.01 + 0.0025   # eps, and the finest step the bisection takes
    assert abs(fine.events[0].time_s - 4.5) <= near and abs(fine.events[3].time_s - 5.5) <= near
    assert simulate([probe], [cell], step=0.25).final_relations() == {}
    far = Actor("urn:x:far", (1.0, 1.0, 1.0), np.array([[0.0, 0, 0], [1e6, 0, 0]]))
    with pytest.raises(ValueError, match="more than 200,000: give a larger step"):
        simulate([far], [cell], step=0.25)


@pytest.mark.slow
def test_a_flight_through_the_extracted_site_follows_the_conceptual_neighbourhood(small_extraction):
    model = small_extraction.model
    regions = model_regions(model)
    # a UAV from one object's centre to the next across the site: through cells, crowns, walls and roofs
    visited = sorted((o for o in model.objects if o.area_class in ("building", "vegetation", "other")),
                     key=lambda o: o.centroid[0])[::4]
    path = np.array([o.centroid for o in visited])
    uav = Actor("urn:x:uav", (1.0, 1.0, 0.5), path, speed=5.0)
    result = simulate([uav], regions, step=0.25)
    assert len(result.events) > 100 and not result.jumps
    assert {e.region for e in result.events if e.region_kind == "cell"} and {
        e.region for e in result.events if e.region_kind == "object"}
    check_history(result, uav, regions)
    coarse = simulate([uav], regions, step=5.0, refine=False)
    assert coarse.jumps   # what a step too large does: it is told, not hidden


def flat_site():
    """Flat ground 50 x 50 m with two 15 m buildings and a 4 m wide street between them."""
    xy = np.mgrid[0:50:0.25, -10:40:0.25].reshape(2, -1).T
    a = ((10, 0, 0), (30, 12, 15))
    b = ((10, 16, 0), (30, 28, 15))
    codes = np.full(len(xy), ASPRS_GROUND)
    z = np.zeros(len(xy))
    for lo, hi in (a, b):
        inside = (xy[:, 0] >= lo[0]) & (xy[:, 0] < hi[0]) & (xy[:, 1] >= lo[1]) & (xy[:, 1] < hi[1])
        codes[inside], z[inside] = ASPRS_BUILDING, hi[2]
    terrain = terrain_grid(np.c_[xy, z], codes)
    objects = [SemanticObject(id=0, area_class="ground", bbox_min=[0, -10, -0.1], bbox_max=[50, 40, 0.1],
                              points=len(xy), centroid=[25, 15, 0])]
    for k, (lo, hi) in enumerate((a, b), start=1):
        objects.append(SemanticObject(id=k, area_class="building", bbox_min=list(lo), bbox_max=list(hi), points=5000,
                                      centroid=[(u + v) / 2 for u, v in zip(lo, hi, strict=True)]))
    return SemanticModel(source="flat-site", objects=objects, terrain=terrain.coverage())


@pytest.fixture(scope="module")
def site_kb(tmp_path_factory):
    data = tmp_path_factory.mktemp("flat")
    kb = KnowledgeBase(data)
    kb.ensure_ontology()
    report = ingest_model(kb, flat_site(), time="2026-03-01T08:00:00Z")
    kb.close()
    return data, report


def test_if_a_building_collapses_into_the_street_the_path_through_it_is_closed(site_kb, tmp_path):
    import shutil

    data = tmp_path / "kb"
    shutil.copytree(site_kb[0], data)
    report = site_kb[1]
    south = report.identities[1]
    with KnowledgeBase(data) as kb:
        before = kb.export("nq")
        answer = collapse_hypothesis(kb, south, start=(3, 14), goal=(45, 14), method="shortest", heap_height=5)
        assert kb.export("nq") == before   # tried on a copy: nothing written
        line = np.array(answer["path"]["geometry"]["coordinates"])
        assert 12 < line[:, 1].min() and line[:, 1].max() < 16   # the path now runs down the street
        assert answer["open"] is False and answer["blocked_by"] == south
        assert answer["blocking_block"].startswith(south + "#debris-")
        assert 10 - 1.5 < answer["blocked_at"][0] < 30 + 1.5 and answer["debris"]["at_rest"]
        assert 2 < answer["debris"]["height_m"] < 8
        # the way around touches no block: the same robot box along it begins no contact with the rubble
        around = answer["alternative"]
        assert around["properties"]["found"] and around["properties"]["length_m"] > answer["path"]["properties"][
            "length_m"]
        blocks = [Region(f"urn:x:block-{k}", "debris", tuple(b[:3]), tuple(b[3:]))
                  for k, b in enumerate(answer["debris"]["boxes"])]
        assert len(blocks) == answer["debris"]["blocks"]
        xy = np.array(around["geometry"]["coordinates"])
        robot = Actor("urn:x:ugv", (0.5, 0.5, 0.5), np.c_[xy, np.zeros(len(xy))])
        assert not simulate([robot], blocks).events
        # a heap too low to reach the street leaves it open
        low = collapse_hypothesis(kb, south, start=(3, 14), goal=(45, 14), method="shortest", heap_height=1.5,
                                  block=1.0)
        assert low["open"] is True and "blocked_by" not in low
        with pytest.raises(ValueError, match="not a building"):
            collapse_hypothesis(kb, report.identities[0], start=(3, 14), goal=(45, 14))


def test_a_run_stores_its_events_in_its_own_graph(site_kb, tmp_path):
    import shutil

    data = tmp_path / "kb"
    shutil.copytree(site_kb[0], data)
    with KnowledgeBase(data) as kb:
        graphs = set(kb.graphs())
        regions = site_regions(kb)
        probe = Actor("urn:x:probe", (1.0, 1.0, 1.0), np.array([[0.0, 5, 20], [40.0, 5, 5]]), virtual=True)
        result = simulate([probe], regions)
        graph = store_run(kb, result, [probe], start="2026-03-01T09:00:00Z")
        assert graph.startswith(SIMULATION_GRAPH_BASE) and set(kb.graphs()) == graphs | {graph}
        rows = list(kb.query(f"""PREFIX sss: <https://w3id.org/sss/ontology#>
            SELECT ?region ?before ?after ?phase ?time WHERE {{ GRAPH <{graph}> {{
              ?e a sss:ContactEvent ; sss:eventActor <urn:x:probe> ; sss:contactWith ?region ;
                 sss:relationBefore ?before ; sss:relationAfter ?after ; sss:contactPhase ?phase ;
                 sss:eventTime ?time ; sss:simulationTime ?t }} }} ORDER BY ?t ?region"""))
        assert len(rows) == len(result.events) > 3
        assert [(r["before"].value, r["after"].value, r["phase"].value) for r in rows] == [
            (e.before, e.after, e.phase) for e in sorted(result.events, key=lambda e: (e.time_s, e.region))]
        assert rows[0]["time"].value.startswith("2026-03-01T09:00")
        assert kb.query("ASK { <urn:x:probe> a <https://w3id.org/sss/ontology#VirtualShape> }")


@pytest.fixture(scope="module")
def server(site_kb, tmp_path_factory):
    import shutil

    data = tmp_path_factory.mktemp("served") / "kb"
    shutil.copytree(site_kb[0], data)
    base, proc = serve_sss(data)
    yield base
    stop_server(proc)


def test_post_simulate_needs_the_token_and_the_hypothesis_does_not(server, site_kb):
    south = site_kb[1].identities[1]
    body = {"waypoints": [[0, 5, 20], [40, 5, 5]], "size": [1, 1, 1], "time": "2026-03-01T09:00:00Z"}
    assert httpx.post(server + "/simulate", json=body).status_code == 401
    r = httpx.post(server + "/simulate", json=body, headers={"authorization": f"Bearer {TOKEN}"}, timeout=60)
    assert r.status_code == 201, r.text
    run = r.json()
    assert run["graph"] in httpx.get(server + "/graphs").json()["graphs"] and run["virtual"] and not run["jumps"]
    assert {e["phase"] for e in run["events"]} == {"begin", "persist", "end"}
    planned = httpx.post(server + "/simulate", json={"from": [3, 14], "to": [45, 14], "method": "shortest"},
                         headers={"authorization": f"Bearer {TOKEN}"}, timeout=60).json()
    assert planned["path"]["coordinates"][0][:2] == [3, 14] and planned["size"] == [0.5, 0.5, 0.5]
    r = httpx.post(server + "/simulate/hypothesis", timeout=120,
                   json={"building": south, "from": [3, 14], "to": [45, 14], "method": "shortest"})
    assert r.status_code == 200, r.text
    assert r.json()["open"] is False and r.json()["blocked_by"] == south
    for path, bad, words in (("/simulate/hypothesis", {"building": south, "from": [3, 14]}, "to"),
                             ("/simulate/hypothesis", {"building": south, "from": [3, 14], "to": [45, 14],
                                                       "heap_height": -1}, "heap_height"),
                             ("/simulate/hypothesis", {"building": "urn:x:none", "from": [3, 14], "to": [45, 14]},
                              "not a building"),
                             ("/simulate", {"waypoints": [[0, 1]]}, "waypoint"),
                             ("/simulate", {"from": [3, 14]}, "either a start and a goal"),
                             ("/simulate", {"waypoints": [[0, 1, 2]], "size": [1, 0, 1]}, "positive")):
        r = httpx.post(server + path, json=bad, headers={"authorization": f"Bearer {TOKEN}"}, timeout=60)
        assert r.status_code in (400, 422) and words in r.json()["error"], (bad, r.text)


def test_sss_simulate_prints_the_events_and_answers_the_hypothesis(site_kb, tmp_path):
    import shutil

    data = tmp_path / "kb"
    shutil.copytree(site_kb[0], data)
    south = site_kb[1].identities[1]
    out = run_sss("simulate", "--waypoint", "0,5,20", "--waypoint", "40,5,5", "--size", "1,1,1", data=data,
                  in_process=True)
    assert out.returncode == 0, out.stderr
    assert " events (begin " in out.stdout and "0 jumps" in out.stdout and "stored in https://w3id.org/sss/graph" \
        "/simulation/" in out.stdout
    out = run_sss("simulate", "--from", "3,14", "--to", "45,14", "--method", "shortest", "--collapse", south,
                  data=data, in_process=True)
    assert out.returncode == 0, out.stderr
    assert "is blocked by the debris of" in out.stdout and "a way around the debris: " in out.stdout
    out = run_sss("simulate", "--collapse", south, data=data, in_process=True)
    assert out.returncode == 1 and "needs --from and --to" in out.stderr

"""The command post's page in a real headless Chromium with no network, against a real `sss serve` on the
demo's knowledge base: it draws what the knowledge base holds, shows an object's facts, and runs the
command post's questions."""

import json
import os
import shutil

import httpx
import pytest
from conftest import run_sss, serve_sss, stop_server

CHROMIUM = shutil.which("chromium")
# SSS_SCREENSHOTS=docs/figures makes the tests leave their screenshots there (docs/api.md shows them)
SCREENSHOTS = os.environ.get("SSS_SCREENSHOTS")


def screenshot(page, name: str) -> None:
    if SCREENSHOTS:
        page.screenshot(path=os.path.join(SCREENSHOTS, name))
needs_chromium = pytest.mark.skipif(CHROMIUM is None and not os.environ.get("CI"),
                                    reason="Debian's chromium is not installed (make install does it as root)")


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    data = tmp_path_factory.mktemp("kb")
    run_sss("demo", "--no-check", data=data, check=True)
    base, proc = serve_sss(data)
    yield base
    stop_server(proc)


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield chromium
        chromium.close()


def open_page(browser, base, tmp_path=None):
    """The page at ``base``, every request outside the server cut as in the field; (page, errors, outside)."""
    page = browser.new_page(viewport={"width": 1400, "height": 900}, accept_downloads=True)
    errors, outside = [], []

    def only_the_server(route):
        if route.request.url.startswith(base):
            route.continue_()
        else:
            outside.append(route.request.url)
            route.abort()

    page.route("**/*", only_the_server)
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(base + "/")
    page.wait_for_function("window.sss && window.sss.ready", timeout=30_000)
    return page, errors, outside


@needs_chromium
@pytest.mark.e2e
def test_the_page_draws_every_building_the_knowledge_base_holds(server, browser):
    page, errors, outside = open_page(browser, server)
    buildings = httpx.get(server + "/objects", params={"area": "building"}).json()["count"]
    cells = len(httpx.get(server + "/cells.geojson").json()["features"])
    assert buildings > 0 and page.evaluate("sss.buildings") == buildings
    # one drawn shape per building and other object (the ground is left out), each an SVG path
    objects = httpx.get(server + "/objects").json()["objects"]
    drawn = page.evaluate("(() => { let n = 0; sss.layers.objects.eachLayer(() => n++); return n; })()")
    assert drawn == sum(o["kind"] != "ground" for o in objects)
    assert page.evaluate("sss.cells.length") == cells and page.evaluate("sss.cellsShown") > 0
    assert f"{buildings} buildings" in page.text_content("#status")
    assert not errors and not outside
    page.close()


@needs_chromium
@pytest.mark.e2e
def test_clicking_a_building_shows_its_facts_relations_and_provenance(server, browser):
    page, errors, _ = open_page(browser, server)
    iri = page.evaluate("sss.objects.find(f => f.properties.kind === 'building').properties.iri")
    at = page.evaluate(f"sss.pixelOf({json.dumps(iri)})")
    page.mouse.click(at["x"], at["y"])
    page.wait_for_selector("#object-detail h2")
    assert page.get_attribute("#object-detail h2", "data-iri") == iri
    detail = page.text_content("#object-detail")
    assert "sss:extractedFrom" in detail and "RCC8 relations" in detail and "graph:ingest/" in detail
    facts = httpx.get(server + "/objects/" + iri.removeprefix("https://w3id.org/sss/data/")).json()
    assert page.locator("#object-detail table").first.locator("tr").count() == len(facts["facts"]) + 1
    screenshot(page, "page_object.png")
    assert not errors
    page.close()


@needs_chromium
@pytest.mark.e2e
def test_a_preset_question_returns_rows_and_downloads_as_csv(server, browser, tmp_path):
    page, errors, _ = open_page(browser, server)
    page.click("#tab-query")
    presets = httpx.get(server + "/queries").json()
    assert page.locator("#presets option").count() == len(presets) > 0
    page.click("#run")
    page.wait_for_selector("#result-table tr:nth-child(2)", timeout=20_000)
    rows = page.locator("#result-table tr").count() - 1
    expected = httpx.post(server + "/sparql", content=presets[0]["query"],
                          headers={"content-type": "application/sparql-query"}).json()["results"]["bindings"]
    assert rows == len(expected) > 0 and f"{rows} rows" in page.text_content("#query-status")
    screenshot(page, "page_query.png")
    with page.expect_download() as download:
        page.click("#csv")
    csv = (tmp_path / "q.csv")
    download.value.save_as(csv)
    lines = csv.read_text().strip().splitlines()
    assert len(lines) == rows + 1 and lines[0].split(",")[0] == page.text_content("#result-table th")
    page.fill("#sparql", "SELECT * WHERE {")
    page.click("#run")
    page.wait_for_selector("#query-status .error")
    assert "SPARQL syntax error" in page.text_content("#query-status")
    assert [e for e in errors if "400" not in e] == []   # the refused query is the only failed request
    page.close()


def _building_with_probability(server):
    return next(o for o in httpx.get(server + "/objects", params={"area": "building"}).json()["objects"]
                if o["victim_probability"] not in (None, "NoVictims"))


def _click(page, iri):
    at = page.evaluate(f"sss.pixelOf({json.dumps(iri)})")
    page.mouse.click(at["x"], at["y"])
    page.wait_for_selector("#state-form")


@needs_chromium
@pytest.mark.e2e
def test_without_the_token_the_page_shows_the_refusal_and_nothing_changes(server, browser):
    page, errors, _ = open_page(browser, server)
    building = _building_with_probability(server)
    _click(page, building["iri"])
    page.check("#state-checked")
    page.click("#state-form button[type=submit]")
    page.wait_for_selector("#state-message .error")
    assert "refused" in page.text_content("#state-message") and "token" in page.text_content("#state-message")
    after = next(o for o in httpx.get(server + "/objects").json()["objects"] if o["iri"] == building["iri"])
    assert after["checked"] == building["checked"] and after["victim_probability"] == building["victim_probability"]
    page.close()


@needs_chromium
@pytest.mark.e2e
def test_marking_a_building_checked_changes_the_knowledge_base_and_the_map(server, browser):
    from conftest import TOKEN

    page, errors, _ = open_page(browser, server)
    page.fill("#token", TOKEN)
    building = _building_with_probability(server)
    _click(page, building["iri"])
    page.check("#state-checked")
    page.select_option("#state-use", "ResidentialBuilding")
    page.fill("#state-victims", "2")
    page.click("#state-form button[type=submit]")
    page.wait_for_function("document.querySelector('#state-message').textContent.startsWith('saved')")
    assert "victim probability NoVictims" in page.text_content("#state-message")
    after = next(o for o in httpx.get(server + "/objects").json()["objects"] if o["iri"] == building["iri"])
    assert after["checked"] is True and after["victim_probability"] == "NoVictims"
    victims = httpx.post(server + "/sparql", data={"query": f"SELECT ?v WHERE {{ ?v a "
                         f"<https://w3id.org/sss/ontology#LiveVictim> ; <https://w3id.org/sss/ontology#"
                         f"victimLocatedIn> <{building['iri']}> }}"}).json()["results"]["bindings"]
    assert len(victims) == 2
    # the map redraws the building from the knowledge base: checked, and its new probability
    page.wait_for_function(f"sss.objects.find(f => f.properties.iri === {json.dumps(building['iri'])})"
                           ".properties.checked === true")
    style = page.evaluate(f"""(() => {{ let s = null; sss.layers.objects.eachLayer(l => {{
        if (l.feature.properties.iri === {json.dumps(building['iri'])}) s = l.options; }}); return s; }})()""")
    assert style["dashArray"] and style["color"] == "#0072B2"
    assert not errors
    page.close()


@needs_chromium
@pytest.mark.e2e
def test_a_path_planned_on_the_map_for_a_robot_or_the_reason_there_is_none(server, browser):
    import numpy as np
    from test_plan_service import far_ends

    from extractors.terrain import BUILDING, TerrainGrid
    from sss_kb.planning import RobotLimits
    from sss_kb.site_demo import UGV

    terrain = TerrainGrid.from_coverage(httpx.get(server + "/terrain").json())
    *_, start, goal = far_ends(terrain, RobotLimits(18, length=0.8, width=0.6))
    page, errors, _ = open_page(browser, server)
    page.click("#tab-plan")
    page.select_option("#plan-robot", UGV)
    page.click("#legend-box summary")   # the legend folded away, as a user would before clicking under it
    # zoomed in on the two ends, as a user would, so that a click lands in its cell
    page.evaluate(f"void sss.map.fitBounds([[{start[1]}, {start[0]}], [{goal[1]}, {goal[0]}]], "
                  f"{{padding: [120, 120], animate: false}})")
    page.click("#plan-pick")
    for x, y in (start, goal):
        at = page.evaluate(f"sss.pixelAt({x}, {y})")
        page.mouse.click(at["x"], at["y"])
    page.wait_for_function("document.querySelector('#plan-status').textContent.includes('path:')", timeout=30_000)
    clicked = [[float(v) for v in page.input_value(f"#plan-{end}").split(",")] for end in ("from", "to")]
    assert np.allclose(clicked, [start, goal], atol=terrain.cell / 2)   # each click lands in its cell
    same = httpx.post(server + "/plan", json={"from": clicked[0], "to": clicked[1], "robot": UGV}).json()
    shown = page.evaluate("sss.lastPlan")
    assert shown["properties"]["found"] and shown["properties"]["robot"]["iri"] == UGV
    assert shown["properties"]["length_m"] == same["properties"]["length_m"]
    assert f"{same['properties']['length_m']:.1f} m" in page.text_content("#plan-status")
    screenshot(page, "page_plan.png")
    building = terrain.centre(*np.argwhere(terrain.classes == BUILDING)[0])
    page.fill("#plan-to", f"{building[0]}, {building[1]}")
    page.click("#plan-run")
    page.wait_for_selector("#plan-reason")
    assert page.text_content("#plan-reason") == "no path: the goal lies in a building cell"
    assert not errors
    page.close()


@needs_chromium
@pytest.mark.e2e
def test_the_page_is_usable_from_the_keyboard_and_on_a_tablet(server, browser):
    page, errors, _ = open_page(browser, server)
    # the tabs, the question and its run are reached and worked with the keyboard alone
    page.focus("#tab-query")
    page.keyboard.press("Enter")
    assert page.is_visible("#query") and not page.is_visible("#object")
    page.focus("#run")
    page.keyboard.press("Enter")
    page.wait_for_selector("#result-table tr:nth-child(2)", timeout=20_000)
    # an object is reached without the mouse too: the list beside the map
    iri = page.evaluate("sss.objects.find(f => f.properties.kind === 'building').properties.iri")
    page.focus("#tab-object")
    page.keyboard.press("Enter")
    page.select_option("#object-list", iri)
    page.wait_for_selector(f"#object-detail h2[data-iri='{iri}']")
    page.close()
    tablet = browser.new_page(viewport={"width": 800, "height": 1280}, is_mobile=True, has_touch=True)
    tablet.goto(server + "/")
    tablet.wait_for_function("window.sss && window.sss.ready", timeout=30_000)
    map_box, panel = tablet.locator("#map").bounding_box(), tablet.locator("#panel").bounding_box()
    assert map_box["width"] == pytest.approx(800, abs=2) and map_box["height"] > 400   # the map above
    assert panel["y"] >= map_box["y"] + map_box["height"] - 1 and panel["width"] > 700   # the panel below it
    assert not tablet.evaluate("document.getElementById('legend-box').open")   # folded on a small screen
    screenshot(tablet, "page_tablet.png")
    tablet.close()
    assert not errors


@needs_chromium
@pytest.mark.e2e
def test_an_ingest_during_the_session_appears_without_a_reload(server, browser, tmp_path):
    # last on this server: the building it adds far off changes the map's extent for the tests after it
    from conftest import WRITE

    from extractors.model import SemanticModel, SemanticObject

    page, errors, _ = open_page(browser, server)
    page.wait_for_function("sss.generation !== undefined && sss.generation !== null", timeout=10_000)
    before = page.evaluate("sss.buildings")
    x0, y0 = page.evaluate("sss.objects[0].geometry.coordinates[0][0]")
    hut = SemanticObject(id=0, area_class="building", bbox_min=[x0 + 200, y0 + 200, 100],
                         bbox_max=[x0 + 210, y0 + 208, 106], points=900, centroid=[x0 + 205, y0 + 204, 103])
    model = tmp_path / "model.json"
    SemanticModel(source="late-scan.las", objects=[hut]).to_json(model)
    r = httpx.post(server + "/ingest", params={"format": "json", "time": "2026-12-13T14:00:00Z"},
                   content=model.read_bytes(), headers=WRITE, timeout=60)
    assert r.status_code == 202, r.text
    page.wait_for_function(f"sss.buildings === {before + 1}", timeout=30_000)
    assert page.evaluate("sss.refreshes") >= 1 and f"{before + 1} buildings" in page.text_content("#status")
    assert not errors
    page.close()


@pytest.mark.e2e
def test_a_statement_about_a_building_is_checked_before_it_is_written(server):
    from conftest import WRITE

    objects = httpx.get(server + "/objects").json()["objects"]
    building = next(o for o in objects if o["kind"] == "building")["iri"].removeprefix("https://w3id.org/sss/data/")
    ground = next(o for o in objects if o["kind"] == "ground")["iri"].removeprefix("https://w3id.org/sss/data/")
    before = httpx.get(server + "/export", params={"format": "nq"}).text
    assert httpx.patch(server + "/objects/" + building, json={"checked": True}).status_code == 401
    for target, body, status, words in ((ground, {"checked": True}, 400, "is not a building"),
                                        (building, {"use": "Castle"}, 400, "unknown building use"),
                                        (building, {}, 400, "state at least one"),
                                        (building, {"live_victims": -1}, 422, "live_victims"),
                                        (building, {"checked": True, "colour": "red"}, 422, "colour"),
                                        ("bad id", {"checked": True}, 400, "not an object id")):
        r = httpx.patch(server + "/objects/" + target, json=body, headers=WRITE)
        assert r.status_code == status and words in r.json()["error"], (body, r.text)
    assert httpx.get(server + "/export", params={"format": "nq"}).text == before
    uses = httpx.get(server + "/building-uses").json()
    assert {"ResidentialBuilding", "SchoolBuilding"} <= {u["use"] for u in uses} and "DebrisHeap" not in str(uses)


@pytest.fixture(scope="module")
def large_site(tmp_path_factory):
    """1,000 buildings and 10,000 space cells, with the rules' facts, served."""
    from extractors.synthetic.site_model import grid_site_model
    from sss_kb.ingest import ingest_model
    from sss_kb.rules import run_rules
    from sss_kb.store import KnowledgeBase

    data = tmp_path_factory.mktemp("large")
    with KnowledgeBase(data) as kb:
        kb.ensure_ontology()
        ingest_model(kb, grid_site_model(1000, 10_000), time="2026-12-13T12:00:00Z")
        run_rules(kb)
    base, proc = serve_sss(data)
    yield base
    stop_server(proc)


@needs_chromium
@pytest.mark.e2e
@pytest.mark.slow
def test_a_site_of_a_thousand_buildings_and_ten_thousand_cells_is_drawn_whole(large_site, browser):
    import time

    started = time.perf_counter()
    page, errors, outside = open_page(browser, large_site)
    ready = time.perf_counter() - started
    assert page.evaluate("sss.buildings") == 1000 and page.evaluate("sss.cells.length") >= 10_000
    drawn = page.evaluate("(() => { let n = 0; sss.layers.objects.eachLayer(() => n++); return n; })()")
    assert drawn == 1000 and page.evaluate("sss.cellsShown") == page.evaluate(
        "sss.cells.filter(f => f.properties.z_min === sss.cellLevels[+document.getElementById('height').value])"
        ".length")
    # bench/page.py times it against its target; here it is only reported
    print(f"\n1,000 buildings and 10,000 cells drawn {ready:.2f} s after the page was asked for")
    screenshot(page, "page_large_site.png")
    assert not errors and not outside
    page.close()


@needs_chromium
@pytest.mark.e2e
def test_on_a_server_with_a_read_token_the_page_asks_for_it(tmp_path, browser):
    run_sss("demo", "--example", "--no-check", data=tmp_path / "kb", check=True)
    base, proc = serve_sss(tmp_path / "kb", env={"SSS_READ_TOKEN": "look-only"})
    try:
        page = browser.new_page()
        page.goto(base + "/")
        page.wait_for_function("document.getElementById('status').textContent.includes('could not be loaded')")
        assert "token" in page.text_content("#status")
        page.fill("#token", "look-only")
        page.press("#token", "Enter")   # the change reloads the page with the token
        page.wait_for_function("window.sss && window.sss.ready", timeout=30_000)
        assert page.evaluate("sss.buildings") == httpx.get(base + "/objects", params={"area": "building"}, headers={
            "authorization": "Bearer look-only"}).json()["count"] > 0
        page.close()
    finally:
        stop_server(proc)

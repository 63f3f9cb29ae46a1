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

"""/docs and /redoc in a real headless Chromium with no network: they draw every operation from the server
alone."""

import os
import shutil

import pytest
from conftest import serve_sss, stop_server

CHROMIUM = shutil.which("chromium")
needs_chromium = pytest.mark.skipif(CHROMIUM is None and not os.environ.get("CI"),
                                    reason="Debian's chromium is not installed (make install does it as root)")


@needs_chromium
@pytest.mark.e2e
def test_the_api_pages_open_offline_in_a_browser(tmp_path):
    from playwright.sync_api import sync_playwright

    from sss_kb.api import create_app

    operations = sum(len(methods) for methods in create_app().openapi()["paths"].values())
    base, proc = serve_sss(tmp_path / "kb")
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
            page = browser.new_page()
            outside, errors = [], []

            def only_the_server(route):   # the field has no network: anything else is cut
                if route.request.url.startswith(base):
                    route.continue_()
                else:
                    outside.append((route.request.resource_type, route.request.url))
                    route.abort()

            page.route("**/*", only_the_server)
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(base + "/docs")
            page.wait_for_selector(".opblock", timeout=30_000)
            drawn = page.locator(".opblock").count()
            page.goto(base + "/redoc")
            page.wait_for_selector("[data-section-id]", timeout=30_000)
            sections = page.locator("[data-section-id]").count()
            browser.close()
    finally:
        stop_server(proc)
    # every script, style and request the pages need comes from the server; ReDoc's bundle names its
    # "powered by" logo on its makers' CDN, an image the page does without
    cut_images = sum(kind == "image" for kind, _ in outside)
    failed_loads = [e for e in errors if e.startswith("Failed to load resource")]
    assert [u for kind, u in outside if kind != "image"] == [] and len(failed_loads) <= cut_images
    assert [e for e in errors if e not in failed_loads] == []
    assert {u for kind, u in outside} <= {"https://cdn.redoc.ly/redoc/logo-mini.svg"}
    assert drawn == operations > 25
    assert sections >= operations

"""Command post page benchmark: the page in headless Chromium on a site of 1,000 buildings and 10,000
space cells (``extractors.synthetic.site_model.grid_site_model``) served by `sss serve`.

Prints, over interleaved rounds of fresh loads:
- the time from navigation until the page has drawn every building and the cells of one level
  (``sss.ready``), target under 2 s;
- the frame intervals while the map is panned (20 pans of 0.1 s), p50 and p95: how responsive it stays;
- the same with the space cells drawn as SVG paths (``?renderer=svg``), Leaflet's default renderer and
  the baseline, beside the canvas the page uses.

    python bench/page.py [--buildings 1000] [--cells 10000] [--rounds 3]
"""

from __future__ import annotations

import argparse
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx

from timing import markdown_table  # bench/timing.py: the script's own folder is on the path

BIN = Path(sys.executable).parent
PAN = """async () => {
    const gaps = []; let last = performance.now(), done = false;
    const tick = now => { gaps.push(now - last); last = now; if (!done) requestAnimationFrame(tick); };
    requestAnimationFrame(tick);
    for (let k = 0; k < 20; k++) {
        sss.map.panBy([k % 2 ? -80 : 80, 30], {animate: true, duration: 0.1});
        await new Promise(r => setTimeout(r, 60));
    }
    done = true;
    gaps.sort((a, b) => a - b);
    return [gaps[Math.floor(gaps.length * 0.5)], gaps[Math.floor(gaps.length * 0.95)]];
}"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def build(folder: Path, buildings: int, cells: int) -> float:
    from extractors.synthetic.site_model import grid_site_model
    from sss_kb.ingest import ingest_model
    from sss_kb.rules import run_rules
    from sss_kb.store import KnowledgeBase

    t = time.perf_counter()
    with KnowledgeBase(folder) as kb:
        kb.ensure_ontology()
        ingest_model(kb, grid_site_model(buildings, cells), time="2026-12-13T12:00:00Z")
        run_rules(kb)
    return time.perf_counter() - t


def load(browser, url: str, buildings: int) -> tuple[float, float, float]:
    page = browser.new_page(viewport={"width": 1400, "height": 900})
    t = time.perf_counter()
    page.goto(url)
    page.wait_for_function("window.sss && window.sss.ready", timeout=120_000)
    ready = time.perf_counter() - t
    assert page.evaluate("sss.buildings") == buildings
    p50, p95 = page.evaluate(PAN)
    page.close()
    return ready, p50, p95


def main() -> None:
    from playwright.sync_api import sync_playwright

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--buildings", type=int, default=1000)
    ap.add_argument("--cells", type=int, default=10_000)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    chromium = shutil.which("chromium")
    if chromium is None:
        print("bench/page.py needs Debian's chromium (make install puts it there as root)")
        return
    with tempfile.TemporaryDirectory(prefix="sss-page-") as tmp:
        seconds = build(Path(tmp) / "kb", args.buildings, args.cells)
        print(f"{args.buildings} buildings and {args.cells} space cells ingested with the rules in {seconds:.1f} s")
        port = free_port()
        base = f"http://127.0.0.1:{port}"
        proc = subprocess.Popen([str(BIN / "sss"), "--data", str(Path(tmp) / "kb"), "serve", "--port", str(port),
                                 "--log-level", "warning"], env={**os.environ, "SSS_TOKEN": "bench"},
                                stdout=subprocess.DEVNULL)
        try:
            for _ in range(600):
                try:
                    httpx.get(base + "/health", timeout=2)
                    break
                except httpx.TransportError:
                    time.sleep(0.2)
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
                runs = {"canvas (SSS)": [], "SVG paths (baseline)": []}
                load(browser, base + "/", args.buildings)   # the server's first answers, not counted
                for _ in range(args.rounds):
                    runs["canvas (SSS)"].append(load(browser, base + "/", args.buildings))
                    runs["SVG paths (baseline)"].append(load(browser, base + "/?renderer=svg", args.buildings))
                browser.close()
        finally:
            proc.terminate()
            proc.wait(timeout=30)
    median = {k: [sorted(v[i] for v in r)[len(r) // 2] for i in range(3)] for k, r in runs.items()}
    base_ready, _, base_p95 = median["SVG paths (baseline)"]
    rows = [[name, f"{ready:.2f} s", f"{base_ready / ready:.2f}", f"{p50:.1f} ms", f"{p95:.1f} ms",
             f"{base_p95 / p95:.2f}"] for name, (ready, p50, p95) in median.items()]
    print(markdown_table(["space cells drawn as", "page ready (median)", "baseline / this", "pan frame p50",
                          "pan frame p95", "baseline p95 / this"], rows))
    ready = median["canvas (SSS)"][0]
    print(f"page ready in {ready:.2f} s with {args.buildings} buildings and {args.cells} cells "
          f"(target under 2 s: {'holds' if ready < 2 else 'MISSED'})")


if __name__ == "__main__":
    main()

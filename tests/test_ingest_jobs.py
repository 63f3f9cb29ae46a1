"""POST /ingest: a point cloud uploaded to a real `sss serve`, extracted and ingested as a job that
GET /jobs/{id} follows; a broken upload fails its job and leaves the knowledge base as it was."""

import time

import httpx
import pytest
from conftest import TOKEN, WRITE, serve_oxigraph, serve_sss, stop_server

from extractors.io import write_cloud


@pytest.fixture(scope="module", params=["embedded", "remote"])
def server(request, tmp_path_factory):
    """`sss serve` with its store on disk, and with its store in a real `oxigraph serve`."""
    if request.param == "embedded":
        base, proc = serve_sss(tmp_path_factory.mktemp("kb"), "--max-upload-mb", 64)
        yield base
        stop_server(proc)
        return
    store, oxigraph = serve_oxigraph()
    base, proc = serve_sss(None, "--max-upload-mb", 64, store=store)
    yield base
    stop_server(proc)
    stop_server(oxigraph)


@pytest.fixture(scope="module")
def laz(small_scan, tmp_path_factory):
    path = tmp_path_factory.mktemp("cloud") / "scan.laz"
    write_cloud(small_scan.cloud, path)
    return path.read_bytes()


def follow(base, job_id, timeout=240):
    """The job's records until it ends: the statuses and stages seen, and the last record."""
    seen, deadline = [], time.monotonic() + timeout
    while time.monotonic() < deadline:
        job = httpx.get(f"{base}/jobs/{job_id}").json()
        seen.append((job["status"], job["stage"]))
        if job["status"] in ("done", "failed"):
            return seen, job
        time.sleep(0.2)
    raise AssertionError(f"job {job_id} did not end in {timeout} s: {seen[-3:]}")


def quads(base):
    return httpx.get(base + "/health", params={"quads": "true"}).json()["quads"]


@pytest.mark.e2e
@pytest.mark.slow
def test_an_uploaded_scan_is_extracted_and_ingested_as_a_job(server, laz):
    before = quads(server)
    r = httpx.post(server + "/ingest", params={"format": "laz", "name": "scan.laz", "time": "2026-05-04T09:30:00Z",
                                               "robot": "https://w3id.org/sss/data/ugv-1"},
                   content=laz, headers=WRITE, timeout=60)
    assert r.status_code == 202, r.text
    job = r.json()
    assert job["status"] in ("queued", "running") and r.headers["location"] == f"/jobs/{job['id']}"
    seen, done = follow(server, job["id"])
    assert done["status"] == "done", done["error"]
    assert done["stages_done"] == done["stages_total"] > 0 and done["finished"] >= done["started"]
    assert any(stage for status, stage in seen if status == "running") or len(seen) == 1
    result = done["result"]
    assert result["counts"]["objects"]["building"] > 0 and result["triples"] > 1000
    assert result["profile"]["chosen"] == "auto" and result["profile"]["profile"] == "terrestrial"
    assert quads(server) > before + result["triples"] - 1
    objects = httpx.get(server + "/objects", params={"area": "building"}).json()
    assert objects["count"] == result["classes"]["Building"]
    assert job["id"] in [j["id"] for j in httpx.get(server + "/jobs").json()]


@pytest.mark.e2e
def test_a_broken_upload_fails_its_job_and_changes_nothing(server, laz):
    before = quads(server)
    r = httpx.post(server + "/ingest", params={"format": "laz"}, content=laz[: len(laz) // 3], headers=WRITE)
    assert r.status_code == 202
    _, done = follow(server, r.json()["id"])
    assert done["status"] == "failed" and done["error"] and "Traceback" not in done["error"]
    assert done["result"] is None and quads(server) == before


@pytest.mark.e2e
def test_uploads_are_refused_without_the_token_or_a_format(server):
    assert httpx.post(server + "/ingest", params={"format": "laz"}, content=b"x").status_code == 401
    r = httpx.post(server + "/ingest", params={"format": "docx"}, content=b"x", headers=WRITE)
    assert r.status_code == 400 and "unknown format" in r.json()["error"]
    assert httpx.post(server + "/ingest", params={"format": "las"}, content=b"", headers=WRITE).status_code == 400
    assert httpx.get(server + "/jobs/nope").status_code == 404


def test_an_upload_over_the_limit_is_refused_and_not_kept(tmp_path, monkeypatch):
    import tempfile

    from fastapi.testclient import TestClient

    from sss_kb.api import create_app

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    client = TestClient(create_app(max_upload_bytes=1000, token=TOKEN), headers=WRITE)
    r = client.post("/ingest", params={"format": "las"}, content=b"x" * 5000)
    assert r.status_code == 413 and "--max-upload-mb" in r.json()["error"]
    assert client.get("/jobs").json() == [] and list(tmp_path.iterdir()) == []


@pytest.mark.e2e
def test_an_unknown_profile_is_refused_before_the_upload_is_kept(server, laz):
    before = quads(server)
    r = httpx.post(server + "/ingest", params={"format": "laz", "profile": "satellite"}, content=laz,
                   headers=WRITE, timeout=60)
    assert r.status_code == 422 and "profile" in r.text
    assert quads(server) == before

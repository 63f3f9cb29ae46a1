import fcntl
import os
import pickle
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = ROOT.parent / "shared" / "data"
BIN = Path(sys.executable).parent
TOKEN = "sss-test-token"   # the write token of the servers the tests start
WRITE = {"authorization": f"Bearer {TOKEN}"}


@pytest.fixture(scope="session")
def oxigraph_server():
    """A real `oxigraph serve` (the PyPI package, in memory) on 127.0.0.1, for the remote back end; its URL."""
    base, proc = serve_oxigraph()
    yield base
    stop_server(proc)


@pytest.fixture(params=["embedded", "remote"])
def new_kb(request):
    """An empty knowledge base on each back end: an embedded store in memory, and a real Oxigraph server
    (emptied first) reached over the SPARQL and Graph Store protocols."""
    from sss_kb.store import KnowledgeBase

    if request.param == "embedded":
        yield KnowledgeBase()
        return
    base = request.getfixturevalue("oxigraph_server")
    httpx.post(base + "/update", content=b"DROP ALL", headers={"content-type": "application/sparql-update"},
               timeout=30).raise_for_status()
    k = KnowledgeBase(store=base)
    yield k
    k.close()


@pytest.fixture
def kb(new_kb):
    """:func:`new_kb` with the ontology loaded."""
    new_kb.ensure_ontology()
    return new_kb


@pytest.fixture(scope="session")
def demo_kb():
    """An in-memory knowledge base holding the ontology and the example scene (read-only use)."""
    from sss_kb.demo import load_demo_scene
    from sss_kb.store import KnowledgeBase

    k = KnowledgeBase()
    load_demo_scene(k)
    return k


class CountingThreads:
    """An app's query threads (``app.state.query_threads``), counting the queries handed to them."""

    def __init__(self, threads):
        self.threads, self.handed = threads, 0

    async def run(self, fn, timeout):
        self.handed += 1
        return await self.threads.run(fn, timeout)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_http(url: str, proc: subprocess.Popen, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            out = proc.stdout.read() if proc.stdout else ""
            raise RuntimeError(f"server exited with {proc.returncode}: {out}")
        try:
            httpx.get(url, timeout=2.0)
            return
        except httpx.TransportError:
            time.sleep(0.2)
    raise TimeoutError(f"{url} did not answer within {timeout} s")


def start_server(cmd: list[str], url: str, env=None) -> subprocess.Popen:
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env={**os.environ, **(env or {})})
    try:
        wait_http(url, proc)
    except Exception:
        proc.kill()
        raise
    return proc


def serve_sss(data, *args, env: dict | None = None, store: str | None = None) -> tuple[str, subprocess.Popen]:
    """`sss serve` on the knowledge base in ``data`` (or in the remote ``store``), on a free port of
    127.0.0.1, with the write token :data:`TOKEN` unless ``env`` says otherwise, and ``args`` as further
    options; (its base URL, the process)."""
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    where = ["--store", store] if store else ["--data", str(data)]
    proc = start_server([str(BIN / "sss"), *where, "serve", "--port", str(port), "--log-level",
                         "warning", *[str(a) for a in args]], base + "/health", env={"SSS_TOKEN": TOKEN, **(env or {})})
    return base, proc


def serve_oxigraph(location=None, *args) -> tuple[str, subprocess.Popen]:
    """A real `oxigraph serve` (the PyPI package) on a free port of 127.0.0.1, in ``location`` or in memory;
    (its base URL, the process)."""
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    where = ["--location", str(location)] if location else []
    proc = start_server([str(BIN / "oxigraph"), "serve", *where, "--bind", f"127.0.0.1:{port}",
                         *[str(a) for a in args]], base + "/")
    return base, proc


def stop_server(proc: subprocess.Popen) -> None:
    proc.terminate()
    try:
        proc.wait(timeout=15)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def run_sss(*args, data=None, check=False, input=None, timeout=300, in_process=False) -> subprocess.CompletedProcess:
    """``sss ARGS`` as a process; ``in_process`` calls the same ``main`` in this one, for a test's further
    calls of a command whose output is text (each process spends about 3 s starting)."""
    cmd = [str(BIN / "sss")] + (["--data", str(data)] if data else []) + [str(a) for a in args]
    if in_process:
        proc = _main_in_process(cmd[1:], input)
    else:
        proc = subprocess.run(cmd, capture_output=True, text=True, input=input, timeout=timeout)
    if check and proc.returncode != 0:
        raise AssertionError(f"{cmd} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
    return proc


def _main_in_process(argv: list[str], input: str | None) -> subprocess.CompletedProcess:
    import contextlib
    import io

    from sss_kb.cli.main import main

    out, err = io.StringIO(), io.StringIO()
    stdin, sys.stdin = sys.stdin, io.StringIO(input or "")
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv)
            except SystemExit as exc:   # argparse
                code = exc.code if isinstance(exc.code, int) else int(exc.code is not None)
    finally:
        sys.stdin = stdin
    return subprocess.CompletedProcess(argv, code or 0, out.getvalue(), err.getvalue())


# On CI the real scans must be there: a missing folder fails there instead of skipping.
_skip_without_data = pytest.mark.skipif(not SHARED_DATA.is_dir() and not os.environ.get("CI"),
                                        reason="../shared/data is not here (and this is not CI)")


def needs_data(test):
    """A test that reads the real scans of ``../shared/data``: marked ``data``, skipped off CI without them."""
    return pytest.mark.data(_skip_without_data(test))


def once_per_run(request, name, make):
    """``make()``, computed by the first xdist worker that needs it; the others load its pickle.

    A session fixture is otherwise made once per worker, and the large extractions would run twice.
    """
    if os.environ.get("PYTEST_XDIST_WORKER") is None:
        return make()
    root = request.getfixturevalue("tmp_path_factory").getbasetemp().parent   # shared by the run's workers
    path = root / f"{name}.pickle"
    with open(root / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)     # a second worker waits here rather than computing it too
        if path.exists():
            return pickle.loads(path.read_bytes())
        value = make()
        path.write_bytes(pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL))
        return value


@pytest.fixture(scope="session")
def extracted_scan(request):
    """The whole pipeline on a 5M-point synthetic scan from 3 scanners (about 30 s, once per run)."""
    def make():
        from extractors.extract import extract
        from extractors.synthetic import synthetic_scan

        scan = synthetic_scan(5_000_000, seed=0, scanners=3)
        return scan, extract(scan.cloud)

    return once_per_run(request, "extracted_scan", make)


@pytest.fixture(scope="session")
def small_scan():
    """A 200k-point synthetic scan (seed 0), shared by the tests that need one."""
    from extractors.synthetic import synthetic_scan

    return synthetic_scan(200_000, seed=0, scanners=2)


@pytest.fixture(scope="session")
def small_extraction(request, small_scan):
    """The whole pipeline, with its defaults, on ``small_scan`` (once per run)."""
    def make():
        from extractors.extract import extract

        return extract(small_scan.cloud)

    return once_per_run(request, "small_extraction", make)


def pytest_collection_modifyitems(config, items):
    """The modules that hold slow tests first, each module's tests together (so that its module-scoped
    fixtures are made once): the workers share out the long tests early, and the run does not end with
    one worker alone on a long test collected last (tests/test_readme.py's walk, say)."""
    slow = {item.path for item in items if item.get_closest_marker("slow") is not None}
    items.sort(key=lambda item: item.path not in slow)

"""`sss serve` runs on jemalloc when the machine has it (Debian's libjemalloc2, which `make` installs)."""

import ctypes.util
import subprocess
import sys

import httpx
import pytest
from conftest import serve_sss, stop_server

HAS_JEMALLOC = ctypes.util.find_library("jemalloc") is not None


@pytest.mark.e2e
def test_the_server_says_which_allocator_it_runs_on(tmp_path):
    for env, expected in (({}, "jemalloc" if HAS_JEMALLOC else "system"), ({"SSS_ALLOCATOR": "system"}, "system")):
        base, proc = serve_sss(tmp_path / "kb", env=env)
        try:
            assert httpx.get(base + "/health", timeout=30).json()["allocator"] == expected, env
        finally:
            stop_server(proc)


@pytest.mark.skipif(not HAS_JEMALLOC, reason="the machine has no jemalloc (apt-get install libjemalloc2)")
def test_the_process_starts_itself_again_once_with_jemalloc(tmp_path):
    code = ("from sss_kb.allocator import allocator, restart_with_jemalloc; print('started', flush=True); "
            "restart_with_jemalloc(); print(allocator())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["started", "started", "jemalloc"], out
    kept = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                          env={"SSS_ALLOCATOR": "system", "PATH": ""}).stdout
    assert kept.split() == ["started", "system"], kept

"""A normal (non-editable) install ships the ontology, the rules and the Java profile checker."""

import subprocess
import sys
import zipfile

import pytest
from conftest import ROOT, once_per_run


@pytest.fixture(scope="module")
def wheel(request, tmp_path_factory):
    """The wheel, built once per run: two builds at once in one source tree share setuptools' build/."""
    def make():
        out = tmp_path_factory.mktemp("wheel")
        proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w",
                               str(out), str(ROOT)], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr[-3000:]
        (whl,) = out.glob("sss-*.whl")
        return whl

    return once_per_run(request, "wheel", make)


@pytest.mark.e2e
def test_wheel_holds_the_data_files(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for module in ("sss", "core", "hdm", "robot", "space", "rcc8", "usar"):
        assert f"sss_kb/ontology_files/{module}.ttl" in names
    for f in ("sss_kb/ontology_files/catalog-v001.xml", "sss_kb/ontology_files/release/sss.owl",
              "sss_kb/ontology_files/examples/demo-scene.ttl", "sss_kb/rule_files/shapes.ttl",
              "sss_kb/java/ProfileCheck.class", "sss_kb/api/static/index.html", "sss_kb/api/static/sss.js",
              "sss_kb/api/static/vendor/leaflet-1.9.4/leaflet.js", "sss_kb/api/static/vendor/leaflet-1.9.4/LICENSE",
              "sss_kb/api/static/vendor/leaflet-1.9.4/images/marker-icon.png"):
        assert f in names, f
    assert any(n.endswith("entry_points.txt") for n in names)


@pytest.mark.e2e
def test_wheel_holds_every_module(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    sources = {str(p.relative_to(ROOT)) for top in ("sss_kb", "extractors") for p in (ROOT / top).rglob("*.py")}
    assert sources and sources <= names, sorted(sources - names)


@pytest.mark.e2e
def test_installed_package_finds_its_files(wheel, tmp_path):
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    code = ("import sys; sys.path.insert(0, sys.argv[1]);"
            "from sss_kb import ontology, rules, demo;"
            "d = ontology.ontology_dir(); assert str(d).startswith(sys.argv[1]), d;"
            "assert len(ontology.merged_graph()) > 1000;"
            "assert rules.shapes_path().is_file() and demo.demo_scene_path().is_file();"
            "print('ok')")
    p = subprocess.run([sys.executable, "-c", code, str(site)], capture_output=True, text=True, cwd=tmp_path)
    assert p.stdout.strip() == "ok", p.stderr

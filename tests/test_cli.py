"""The `sss` command line, run as a subprocess the way a user runs it."""

import json

import pytest
import rdflib
from conftest import run_sss

GOOD = """@prefix sss: <https://w3id.org/sss/ontology#> .
@prefix data: <https://w3id.org/sss/data/> .
data:b1 a sss:ResidentialBuilding ; sss:hasDamageLevel sss:HeavyDamage .
"""


def _commands(parser, prefix=()):
    """Every command path of the parser, the top level included: ``(), ("kb",), ("kb", "load"), ...``."""
    import argparse

    yield prefix
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _commands(sub, (*prefix, name))


def _all_commands():
    from sss_kb.cli import build_parser

    return list(_commands(build_parser()))


def test_help_covers_the_commands_of_the_readme():
    names = {" ".join(c) for c in _all_commands()}
    assert {"kb load", "query", "extract", "rcc8 relate", "consistency", "serve", "scene synth"} <= names


@pytest.mark.e2e
@pytest.mark.parametrize("args", _all_commands(), ids=lambda c: " ".join(c) or "sss")
def test_every_command_has_help(args):
    p = run_sss(*args, "--help")
    assert p.returncode == 0 and "usage: sss" in p.stdout


@pytest.mark.e2e
def test_query_help_imports_no_numba():
    """The knowledge-base commands start without compiling (or even importing) the point-cloud kernels."""
    import subprocess
    import sys

    code = ("import sys; from sss_kb.cli import main\n"
            "try:\n    main(['query', '--help'])\nexcept SystemExit:\n    pass\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('numba', 'numpy', 'open3d')))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert p.stdout.strip().splitlines()[-1] == "[]"


@pytest.mark.e2e
@pytest.mark.slow
def test_load_query_export(tmp_path):
    data = tmp_path / "kb"
    f = tmp_path / "scene.ttl"
    f.write_text(GOOD)
    p = run_sss("kb", "load", f, "--robot", "https://w3id.org/sss/data/ugv-1", data=data, check=True)
    assert "loaded 2 triples" in p.stdout
    q = "SELECT ?b WHERE { ?b sss:hasDamageLevel sss:HeavyDamage }"
    out = json.loads(run_sss("query", "--prefixes", q, data=data, check=True).stdout)
    assert out["results"]["bindings"][0]["b"]["value"] == "https://w3id.org/sss/data/b1"
    csv = run_sss("query", "--prefixes", "--format", "csv", q, data=data, check=True).stdout
    assert csv.splitlines()[1].strip() == "https://w3id.org/sss/data/b1"
    assert "data:b1" in run_sss("query", "--prefixes", "--format", "table", "-", data=data, input=q, check=True).stdout
    assert "conforms" in run_sss("kb", "validate", data=data, check=True).stdout
    graphs = run_sss("kb", "graphs", data=data, check=True).stdout
    assert "scene.ttl" in graphs and "ugv-1" in graphs
    out_file = tmp_path / "kb.jsonld"
    run_sss("export", "--format", "jsonld", "--out", out_file, data=data, check=True)
    g = rdflib.Graph().parse(out_file, format="json-ld")
    assert (rdflib.URIRef("https://w3id.org/sss/data/b1"), None, None) in g


@pytest.mark.e2e
def test_errors_exit_1_with_a_message(tmp_path):
    data = tmp_path / "kb"
    bad = tmp_path / "bad.ttl"
    bad.write_text(GOOD + "data:b2 a sss:Building ] .\ndata:b3 a sss:Building .\n")
    p = run_sss("kb", "load", bad, data=data)
    assert p.returncode == 1 and "bad.ttl:4" in p.stderr and "Traceback" not in p.stderr
    p = run_sss("query", "SELECT WHERE {", data=data)
    assert p.returncode == 1 and "SPARQL syntax error" in p.stderr


@pytest.mark.e2e
def test_update_then_query(tmp_path):
    data = tmp_path / "kb"
    run_sss("update", "--prefixes", "INSERT DATA { data:v1 a sss:LiveVictim }", data=data, check=True)
    out = run_sss("query", "--prefixes", "--format", "csv", "SELECT ?v WHERE { ?v a sss:LiveVictim }",
                  data=data, check=True).stdout
    assert "https://w3id.org/sss/data/v1" in out


@pytest.mark.e2e
@pytest.mark.slow
def test_ontology_check_with_conflicting_data_exits_1_and_names_both(tmp_path):
    f = tmp_path / "conflict.ttl"
    f.write_text(GOOD + "data:b2 a sss:SchoolBuilding .\ndata:b1 sss:DC data:b2 .\ndata:b1 sss:EC data:b2 .\n")
    p = run_sss("ontology", "check", "--no-profile", "--with", f)
    assert p.returncode == 1, p.stdout + p.stderr
    assert "https://w3id.org/sss/data/b1" in p.stdout and "https://w3id.org/sss/data/b2" in p.stdout
    assert "INCONSISTENT" in p.stdout


@pytest.mark.e2e
@pytest.mark.slow
def test_ontology_check_passes_and_build_writes(tmp_path):
    p = run_sss("ontology", "check")
    assert p.returncode == 0, p.stdout + p.stderr
    assert "OWL 2 DL profile: ok" in p.stdout and "HermiT consistency: consistent" in p.stdout
    out = tmp_path / "sss.owl"
    run_sss("ontology", "build", "--out", out, check=True)
    assert len(rdflib.Graph().parse(out, format="xml")) > 1000


@pytest.mark.e2e
@pytest.mark.slow
def test_the_example_scene_prints_answers_and_is_repeatable(tmp_path):
    data = tmp_path / "kb"
    p = run_sss("demo", "--example", data=data, check=True)
    assert "primary school" in p.stdout and "collapsed" in p.stdout
    assert "attention needed" in p.stdout and "C-1" in p.stdout
    assert "HermiT (owlready2) on ontology + scene: consistent" in p.stdout
    again = run_sss("demo", "--example", "--no-check", data=data, check=True)
    first_size = [line for line in p.stdout.splitlines() if line.strip().startswith("store:")]
    assert first_size == [line for line in again.stdout.splitlines() if line.strip().startswith("store:")]


@pytest.mark.e2e
@pytest.mark.slow
def test_sss_demo_runs_the_chain_from_a_scan(tmp_path):
    p = run_sss("demo", "--size", "60", "--points", "80000", data=tmp_path / "kb", check=True)   # HermiT included
    for step in ("1. scan", "2. extract", "3. ingest", "4. rules", "5. SHACL shapes: the data conforms",
                 "RCC8 network of", "HermiT on ontology + data: consistent", "its victim probability is now no victims",
                 "Q1.", "Q2.", "Q3."):
        assert step in p.stdout, step
"""The knowledge base: transactional loads, named graphs with PROV-O, SPARQL on Oxigraph, export."""

import json

import pyoxigraph as ox
import pytest
import rdflib

from sss_kb.results import serialize_result
from sss_kb.store import KnowledgeBase, KnowledgeBaseError, LoadError, QueryError
from sss_kb.vocab import INGEST_GRAPH_BASE, ONTOLOGY_GRAPH, SPARQL_PREFIXES, VERSION_IRI

GOOD = """@prefix sss: <https://w3id.org/sss/ontology#> .
@prefix data: <https://w3id.org/sss/data/> .
data:b1 a sss:ResidentialBuilding ; sss:hasDamageLevel sss:HeavyDamage .
data:b2 a sss:SchoolBuilding ; sss:hasDamageLevel sss:Collapsed .
"""

BAD_AT_LINE_5 = """@prefix sss: <https://w3id.org/sss/ontology#> .
@prefix data: <https://w3id.org/sss/data/> .
data:b3 a sss:OfficeBuilding .
data:b4 a sss:ChurchBuilding .
data:b5 a sss:ResidentialBuilding ; sss:buildingLevels "3 .
data:b6 a sss:Building .
"""


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def count(kb, sparql):
    return int(next(iter(kb.query(SPARQL_PREFIXES + sparql)))[0].value)


def test_ontology_graph_is_loaded_once_per_version(kb):
    assert kb.ontology_version() == VERSION_IRI
    n = kb.graph_size(ONTOLOGY_GRAPH)
    assert n > 1000
    assert kb.ensure_ontology() is False
    assert kb.ensure_ontology(force=True) is True
    assert kb.graph_size(ONTOLOGY_GRAPH) == n


def test_load_goes_to_its_own_graph_with_provenance(kb, tmp_path):
    f = write(tmp_path, "scene.ttl", GOOD)
    r = kb.load_file(f, robot="https://w3id.org/sss/data/ugv-1", scanner="https://w3id.org/sss/data/zf-1")
    assert r.graph.startswith(INGEST_GRAPH_BASE) and r.triples == 4
    (ing,) = kb.ingests()
    assert ing["g"] == r.graph and ing["source"] == f.resolve().as_uri()
    assert ing["robot"] == "https://w3id.org/sss/data/ugv-1" and ing["n"] == "4"
    q = f"""SELECT (COUNT(*) AS ?n) WHERE {{ GRAPH <{r.graph}> {{
        <{r.graph}> prov:wasGeneratedBy ?a . ?a a sss:Ingest ; prov:startedAtTime ?t0 ; prov:endedAtTime ?t1 ;
        prov:used <{r.source}> ; prov:wasAssociatedWith <https://w3id.org/sss/data/zf-1> }} }}"""
    assert count(kb, q) == 1
    # the default graph is the union: queries need not name graphs
    assert count(kb, "SELECT (COUNT(?b) AS ?n) WHERE { ?b a/rdfs:subClassOf* sss:Building }") == 2


def test_a_file_with_an_error_is_refused_with_its_line_and_nothing_is_added(kb, tmp_path):
    kb.load_file(write(tmp_path, "good.ttl", GOOD))
    before = len(kb)
    graphs = kb.graphs()
    with pytest.raises(LoadError) as err:
        kb.load_file(write(tmp_path, "bad.ttl", BAD_AT_LINE_5))
    assert "bad.ttl:5" in str(err.value) and "nothing was loaded" in str(err.value)
    assert len(kb) == before and kb.graphs() == graphs


@pytest.mark.parametrize("text,fmt", [
    ("<http://a> <http://b> <http://c> .\n<http://a> <http://b> \n", "nt"),
    ("<?xml version='1.0'?>\n<rdf:RDF xmlns:rdf='http://www.w3.org/1999/02/22-rdf-syntax-ns#'>\n"
     "<rdf:Description>\n", "owl"),
    ('{"@id": "http://a", "http://b": ', "jsonld"),
])
def test_truncated_files_in_other_formats_are_refused(kb, tmp_path, text, fmt):
    before = len(kb)
    with pytest.raises(LoadError):
        kb.load_file(write(tmp_path, f"t.{fmt}", text))
    assert len(kb) == before


def test_unknown_format_and_missing_file(kb, tmp_path):
    with pytest.raises(LoadError, match="extension"):
        kb.load_file(write(tmp_path, "scene.las", "not rdf"))
    with pytest.raises(LoadError, match="no such file"):
        kb.load_file(tmp_path / "nope.ttl")


def test_graph_option_replace_and_reserved_graphs(kb, tmp_path):
    f = write(tmp_path, "scene.ttl", GOOD)
    g = "https://example.org/graph/scan-7"
    kb.load_file(f, graph=g)
    with pytest.raises(KnowledgeBaseError, match="already holds data"):
        kb.load_file(f, graph=g)
    kb.load_file(write(tmp_path, "one.ttl", GOOD.split("data:b2")[0]), graph=g, replace=True)
    assert count(kb, f"SELECT (COUNT(*) AS ?n) WHERE {{ GRAPH <{g}> {{ ?b sss:hasDamageLevel ?d }} }}") == 1
    with pytest.raises(KnowledgeBaseError, match="reserved"):
        kb.load_file(f, graph=ONTOLOGY_GRAPH)
    with pytest.raises(KnowledgeBaseError, match="absolute IRI"):
        kb.load_file(f, graph="not an iri")


def test_persists_in_a_directory(tmp_path):
    d = tmp_path / "kb"
    with KnowledgeBase(d) as kb:
        kb.ensure_ontology()
        r = kb.load_file(write(tmp_path, "s.ttl", GOOD))
        n = len(kb)
    with KnowledgeBase(d) as kb:
        assert len(kb) == n and r.graph in kb.graphs()
        assert kb.ensure_ontology() is False


@pytest.mark.e2e
def test_a_second_writer_gets_a_clear_message(tmp_path):
    import subprocess
    import sys

    d = tmp_path / "kb"
    with KnowledgeBase(d):
        code = f"from sss_kb.store import KnowledgeBase\nKnowledgeBase({str(d)!r})"
        p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode != 0 and "open in another process" in p.stderr


def test_bad_sparql_names_the_problem(kb):
    with pytest.raises(QueryError, match="syntax error.*1:"):
        kb.query("SELECT ?x WHERE { ?x ")
    with pytest.raises(QueryError, match="Update syntax error"):
        kb.update("INSERT DATA { <a> }")


def test_update_is_visible_and_atomic(kb):
    kb.update(SPARQL_PREFIXES + "INSERT DATA { GRAPH <https://example.org/manual> { data:v1 a sss:LiveVictim } }")
    assert count(kb, "SELECT (COUNT(*) AS ?n) WHERE { ?v a sss:LiveVictim }") == 1
    before = len(kb)
    with pytest.raises(QueryError):
        # the second operation fails (LOAD of a missing file), so the first must not stick
        kb.update(SPARQL_PREFIXES + "INSERT DATA { data:v2 a sss:LiveVictim } ; LOAD <file:///does/not/exist.ttl>")
    assert len(kb) == before


def test_result_formats(kb, tmp_path):
    kb.load_file(write(tmp_path, "s.ttl", GOOD))
    q = SPARQL_PREFIXES + "SELECT ?b ?d WHERE { ?b sss:hasDamageLevel ?d } ORDER BY ?b"
    js = json.loads(serialize_result(kb.query(q), "json"))
    assert js["head"]["vars"] == ["b", "d"] and len(js["results"]["bindings"]) == 2
    csv = serialize_result(kb.query(q), "csv").splitlines()
    assert csv[0].strip() == "b,d" and csv[1].startswith("https://w3id.org/sss/data/b1")
    tab = serialize_result(kb.query(q), "table")
    assert "data:b1" in tab and "sss:HeavyDamage" in tab
    assert serialize_result(kb.query("ASK { ?s ?p ?o }"), "table") == "true"
    construct = serialize_result(kb.query(SPARQL_PREFIXES + "CONSTRUCT { ?b a sss:Building } "
                                          "WHERE { ?b sss:hasDamageLevel ?d }"), "json")
    assert len(rdflib.Graph().parse(data=construct, format="turtle")) == 2


@pytest.mark.parametrize("fmt,rdflib_fmt", [("ttl", "turtle"), ("owl", "xml"), ("jsonld", "json-ld"), ("nt", "nt")])
def test_export_round_trips(kb, tmp_path, fmt, rdflib_fmt):
    kb.load_file(write(tmp_path, "s.ttl", GOOD))
    data = kb.export(fmt)
    g = rdflib.Graph().parse(data=data, format=rdflib_fmt)
    assert len(g) == len({q.triple for q in kb.store})
    only = rdflib.Graph().parse(data=kb.export(fmt, include_ontology=False), format=rdflib_fmt)
    assert len(only) < 100


def test_export_dataset_keeps_graphs(kb, tmp_path):
    r = kb.load_file(write(tmp_path, "s.ttl", GOOD))
    ds = ox.Store()
    ds.load(kb.export("nq"), format=ox.RdfFormat.N_QUADS)
    assert {g.value for g in ds.named_graphs()} == set(kb.graphs())
    assert len(ds) == len(kb)
    assert r.graph in {g.value for g in ds.named_graphs()}

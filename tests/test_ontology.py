"""The ontology modules, the release file, and `sss ontology check`."""

import xml.etree.ElementTree as ET
from itertools import combinations

import pytest
import rdflib
from rdflib import URIRef
from rdflib.collection import Collection
from rdflib.compare import isomorphic
from rdflib.namespace import OWL, RDF, RDFS

from sss_kb import ontology
from sss_kb.ontology import check_ontology
from sss_kb.qstrr.relations import CONVERSE_NAMES, NAMES
from sss_kb.vocab import GEO, SSS

DATA = rdflib.Namespace("https://w3id.org/sss/data/")


@pytest.fixture(scope="module")
def modules():
    return ontology.load_modules()


@pytest.fixture(scope="module")
def merged(modules):
    return ontology.merged_graph(modules)


def test_every_module_parses_and_has_a_dated_header(modules):
    assert set(modules) == {"sss", *ontology.MODULES}
    for name, g in modules.items():
        assert len(g) > 5, name
    assert ontology.check_module_headers(modules) == []


def test_header_check_catches_a_missing_licence(modules):
    broken = dict(modules)
    g = rdflib.Graph() + modules["hdm"]
    g.remove((URIRef(ontology.module_iri("hdm")), rdflib.namespace.DCTERMS.license, None))
    broken["hdm"] = g
    findings = ontology.check_module_headers(broken)
    assert len(findings) == 1 and "license" in findings[0].message


def test_catalog_maps_every_import_to_a_local_file(modules):
    root = ET.parse(ontology.ontology_dir() / "catalog-v001.xml").getroot()
    mapping = {u.get("name"): u.get("uri") for u in root}
    imports = {str(o) for g in modules.values() for o in g.objects(None, OWL.imports)}
    assert imports, "modules import one another"
    for iri in imports | {ontology.module_iri(n) for n in modules}:
        assert iri in mapping, iri
        assert (ontology.ontology_dir() / mapping[iri]).is_file()


def test_imports_resolve_to_the_module_with_that_iri(modules):
    for g in modules.values():
        for target in g.objects(None, OWL.imports):
            name = str(target).rsplit("/", 1)[-1]
            assert (URIRef(target), RDF.type, OWL.Ontology) in modules[name]


def test_every_class_and_property_is_labelled_and_defined(merged):
    findings = [f for f in ontology.check_annotations(merged)]
    assert findings == [], findings[:5]


def test_annotation_check_catches_a_missing_definition(merged):
    g = rdflib.Graph() + merged
    g.remove((SSS.Building, rdflib.namespace.SKOS.definition, None))
    assert [f.subjects for f in ontology.check_annotations(g)] == [[str(SSS.Building)]]


def test_every_sss_class_has_an_hdm_group(merged):
    groups = {SSS.PureHDM, SSS.ExtendedHDM, SSS.NonHDM}
    for c in merged.subjects(RDF.type, OWL.Class):
        if isinstance(c, URIRef) and str(c).startswith(str(SSS)):
            assert merged.value(c, SSS.hdmGroup) in groups, c


def test_hdm_concepts_carry_osm_tags(merged):
    assert "building=residential" in {str(t) for t in merged.objects(SSS.ResidentialBuilding, SSS.osmTag)}
    for c in (SSS.Road, SSS.Bridge, SSS.Debris, SSS.RoadDamage, SSS.Landslide, SSS.BridgeDamage,
              SSS.HealthFacility, SSS.Shelter, SSS.Vehicle, SSS.SchoolBuilding, SSS.HospitalBuilding):
        assert merged.value(c, SSS.osmTag) is not None, c


def test_damage_levels_are_ordered(merged):
    ranks = {str(merged.value(d, RDFS.label)): int(merged.value(d, SSS.damageRank))
             for d in merged.subjects(RDF.type, SSS.DamageLevel)}
    assert sorted(ranks, key=ranks.get) == ["none", "light", "medium", "heavy", "collapsed"]


def test_rcc8_axioms(merged):
    props = [SSS[n] for n in NAMES]
    for name, p in zip(NAMES, props, strict=True):
        assert (p, RDF.type, OWL.ObjectProperty) in merged
        assert (p, RDFS.subPropertyOf, GEO["rcc8" + name.lower()]) in merged
        assert ((p, RDF.type, OWL.SymmetricProperty) in merged) == (name in ("DC", "EC", "PO", "EQ"))
        assert (p, RDF.type, OWL.TransitiveProperty) not in merged
        assert merged.value(None, OWL.propertyChainAxiom, None) is None
    inverse_pairs = {frozenset((a, b)) for a, b in merged.subject_objects(OWL.inverseOf)
                     if a in props or b in props}
    assert inverse_pairs == {frozenset((SSS.TPP, SSS.TPPi)), frozenset((SSS.NTPP, SSS.NTPPi))}
    for a, b in CONVERSE_NAMES.items():
        if a != b:
            assert frozenset((SSS[a], SSS[b])) in inverse_pairs
    disjoint_sets = [set(Collection(merged, merged.value(n, OWL.members)))
                     for n in merged.subjects(RDF.type, OWL.AllDisjointProperties)]
    for a, b in combinations(props, 2):
        assert any(a in s and b in s for s in disjoint_sets), (a, b)
    assert ontology.non_simple_properties(merged) & set(props) == set()


def test_simple_property_rule_catches_a_transitive_rcc8_relation(merged):
    g = rdflib.Graph() + merged
    g.add((SSS.NTPP, RDF.type, OWL.TransitiveProperty))
    findings = ontology.check_simple_properties(g)
    assert any(str(SSS.NTPP) in f.subjects for f in findings)
    # NTPPi is the inverse of a transitive property, so it is not simple either
    assert SSS.NTPPi in ontology.non_simple_properties(g)


def test_simple_property_rule_catches_a_chain_onto_a_super_property(merged):
    g = rdflib.Graph() + merged
    chain = rdflib.BNode()
    Collection(g, chain, [SSS.EC, SSS.EC])
    g.add((SSS.connected, OWL.propertyChainAxiom, chain))
    sub = SSS.touchesTwice
    g.add((sub, RDF.type, OWL.ObjectProperty))
    g.add((SSS.PO, RDFS.subPropertyOf, sub))
    g.add((sub, OWL.propertyChainAxiom, chain))
    assert str(SSS.PO) not in {s for f in ontology.check_simple_properties(g) for s in f.subjects}
    assert sub in ontology.non_simple_properties(g)


@pytest.mark.slow
def test_release_file_is_up_to_date_and_loads_in_owlready2(merged):
    release = ontology.default_release_path()
    assert release.is_file(), "run `sss ontology build`"
    g = rdflib.Graph().parse(release, format="xml")
    assert isomorphic(g, merged), "ontology/release/sss.owl is stale: run `sss ontology build`"
    import owlready2

    world = owlready2.World()
    onto = world.get_ontology(release.as_uri()).load()
    assert onto.base_iri.startswith("https://w3id.org/sss/ontology")
    assert world["https://w3id.org/sss/ontology#UGV"] is not None
    assert world["https://w3id.org/sss/ontology#DC"] is not None
    from sss_kb.ontology.reasoners import _owlready2

    _owlready2().sync_reasoner_hermit(world, debug=0)  # raises if HermiT finds the release inconsistent
    world.close()


def test_build_writes_rdfxml_where_asked(tmp_path, merged):
    out = ontology.build_release(tmp_path / "x" / "sss.owl")
    assert isomorphic(rdflib.Graph().parse(out, format="xml"), merged)


@pytest.mark.slow
def test_ontology_is_owl2_dl_and_consistent():
    report = check_ontology()
    assert report.in_owl2_dl is True, report.text()
    assert report.consistent is True, report.text()
    assert report.ok


def test_profile_checker_reports_violations(merged):
    from sss_kb.ontology.reasoners import owl2_dl_violations

    g = rdflib.Graph() + merged
    g.add((SSS.DC, RDF.type, OWL.TransitiveProperty))
    violations = owl2_dl_violations(g)
    assert any("non-simple" in v and "DisjointObjectProperties" in v for v in violations)


@pytest.mark.slow
def test_dc_and_ec_between_the_same_individuals_is_reported_by_name():
    data = rdflib.Graph()
    a, b = DATA["building-a"], DATA["building-b"]
    data.add((a, RDF.type, SSS.ResidentialBuilding))
    data.add((b, RDF.type, SSS.SchoolBuilding))
    data.add((a, SSS.DC, b))
    data.add((a, SSS.EC, b))
    report = check_ontology(data, profile=False)
    assert report.consistent is False
    assert not report.ok
    assert set(report.named_individuals()) == {str(a), str(b)}
    text = report.text()
    assert str(a) in text and str(b) in text and "INCONSISTENT" in text


@pytest.mark.slow
def test_consistent_data_passes():
    data = rdflib.Graph()
    a, b = DATA["building-a"], DATA["ground-1"]
    data.add((a, RDF.type, SSS.ResidentialBuilding))
    data.add((b, RDF.type, SSS.Ground))
    data.add((a, SSS.EC, b))
    report = check_ontology(data, profile=False)
    assert report.consistent is True and report.ok


@pytest.mark.slow
def test_disjoint_classes_clash_is_explained_by_name():
    data = rdflib.Graph()
    r = DATA["robot-x"]
    data.add((r, RDF.type, SSS.UGV))
    data.add((r, RDF.type, SSS.UAV))
    report = check_ontology(data, profile=False)
    assert report.consistent is False
    assert report.named_individuals() == [str(r)]

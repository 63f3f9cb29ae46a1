"""SHACL integrity shapes."""

import pytest
import rdflib
from rdflib import Literal
from rdflib.namespace import RDF, XSD

from sss_kb.demo import demo_scene_path
from sss_kb.rules import validate
from sss_kb.vocab import SSS

DATA = rdflib.Namespace("https://w3id.org/sss/data/")


@pytest.mark.slow
def test_demo_scene_conforms():
    assert validate(rdflib.Graph().parse(demo_scene_path())) == []


@pytest.mark.slow
def test_broken_facts_are_reported_with_their_focus():
    g = rdflib.Graph()
    box, cell, robot, school = DATA["box"], DATA["cell"], DATA["ugv"], DATA["school"]
    g.add((box, RDF.type, SSS.BoundingBox))
    for p, v in (("minX", 5.0), ("minY", 0.0), ("minZ", 0.0), ("maxX", 1.0), ("maxY", 1.0), ("maxZ", 1.0)):
        g.add((box, SSS[p], Literal(v, datatype=XSD.double)))
    g.add((cell, RDF.type, SSS.SpaceCell))
    g.add((robot, RDF.type, SSS.UGV))
    g.add((robot, SSS.maxSlope, Literal(120.0, datatype=XSD.double)))
    g.add((school, RDF.type, SSS.SchoolBuilding))       # a Building only by RDFS inference
    g.add((school, SSS.hasDamageLevel, SSS.LightDamage))
    g.add((school, SSS.hasDamageLevel, SSS.Collapsed))
    focus = {v.focus for v in validate(g)}
    assert focus == {str(box), str(cell), str(robot), str(school)}


BROKEN = """
data:box a sss:BoundingBox ; sss:minX 5e0 ; sss:minY 0e0 ; sss:minZ 0e0 ; sss:maxX 1e0 ; sss:maxY 1e0 ; sss:maxZ 1e0 .
data:cell-a a sss:SpaceCell .
data:cell-b a sss:SpaceCell ; sss:hasSpaceStatus sss:Free , sss:Dangerous .
data:b1 a sss:SchoolBuilding ; sss:hasDamageLevel sss:LightDamage , sss:Collapsed ; sss:heightLoss 1.5e0 .
data:b2 a sss:ResidentialBuilding ; sss:hasDamageLevel sss:Night ; sss:estimatedDamageLevel sss:Daytime ;
    sss:buildingLevels 300 ; sss:victimProbability sss:Collapsed ; sss:isChecked true .
data:b3 a sss:Building ; sss:isChecked "yes" ; sss:checkedAt "today" .
data:s1 a sss:Scenario ; sss:disasterTime sss:Daytime .
data:s2 a sss:Scenario .
data:w1 a sss:Worksite ; sss:hasTriageCategory sss:TriageA , sss:TriageB ; sss:voidSize sss:Night ;
    sss:rescueEffort sss:SmallRescueEffort , sss:LargeRescueEffort .
data:g1 a sss:Ground ; sss:ugvPassable "maybe" .
data:nowhere sss:EC data:g1 .
sss:LightDamage sss:PO data:g1 .
data:ugv a sss:UGV ; sss:maxSlope 120e0 ; sss:maxLaserRange -1e0 .
"""


@pytest.fixture(scope="module")
def broken_kb():
    from sss_kb.store import KnowledgeBase
    from sss_kb.vocab import SPARQL_PREFIXES

    kb = KnowledgeBase()
    kb.ensure_ontology()
    kb.update(SPARQL_PREFIXES + "INSERT DATA { GRAPH <https://w3id.org/sss/graph/ingest/broken> {" + BROKEN + "} }")
    return kb


@pytest.mark.slow
def test_oxigraph_and_pyshacl_report_the_same_violations(broken_kb):
    from sss_kb.rules import validate_store

    ours = validate_store(broken_kb.store)
    theirs = validate(broken_kb.data_graph(include_inferred=True))
    assert {(v.focus, v.path) for v in ours} == {(v.focus, v.path) for v in theirs}
    focus = {v.focus.rsplit("/", 1)[-1].rsplit("#", 1)[-1] for v in ours}
    assert focus == {"box", "cell-a", "cell-b", "b1", "b2", "b3", "s1", "s2", "w1", "g1", "nowhere", "LightDamage",
                     "ugv"}
    paths = {(v.focus.rsplit("/", 1)[-1], (v.path or "").rsplit("#", 1)[-1]) for v in ours}
    for expected in (("b1", "hasDamageLevel"), ("b1", "heightLoss"), ("b2", "hasDamageLevel"),
                     ("b2", "estimatedDamageLevel"), ("b2", "buildingLevels"), ("b2", "victimProbability"),
                     ("b2", ""), ("b3", "isChecked"), ("b3", "checkedAt"), ("s2", "disasterTime"), ("w1", "voidSize"),
                     ("w1", "hasTriageCategory"), ("w1", "rescueEffort"), ("g1", "ugvPassable")):
        assert expected in paths, expected


def test_a_shape_the_compiler_does_not_know_is_refused():
    from sss_kb.rules import ShapeError, compile_shapes

    shapes = rdflib.Graph().parse(format="turtle", data="""
        @prefix sh: <http://www.w3.org/ns/shacl#> . @prefix sss: <https://w3id.org/sss/ontology#> .
        <urn:s> a sh:NodeShape ; sh:targetClass sss:Building ;
            sh:property [ sh:path sss:isChecked ; sh:pattern "^t" ] .""")
    with pytest.raises(ShapeError, match="pattern"):
        compile_shapes(shapes)
    shapes = rdflib.Graph().parse(format="turtle", data="""
        @prefix sh: <http://www.w3.org/ns/shacl#> . @prefix sss: <https://w3id.org/sss/ontology#> .
        <urn:s> a sh:NodeShape ; sh:targetNode sss:Building .""")
    with pytest.raises(ShapeError):
        compile_shapes(shapes)


def test_get_validate_answers_the_violations(broken_kb):
    from fastapi.testclient import TestClient

    from sss_kb.api import create_app

    app = create_app()
    app.state.kb.store.extend(broken_kb.store.quads_for_pattern(None, None, None, None))
    body = TestClient(app).get("/validate").json()
    assert body["conforms"] is False
    assert {"focus": "https://w3id.org/sss/data/box", "path": "https://w3id.org/sss/ontology#minX",
            "message": "minX must not exceed maxX"} in body["violations"]

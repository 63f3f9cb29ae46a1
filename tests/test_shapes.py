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

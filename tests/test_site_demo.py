"""`sss demo`: the chain from a synthetic scan to a command post's answers, run in process."""

import pytest

from sss_kb.site_demo import QUESTIONS, run_site_demo
from sss_kb.store import KnowledgeBase


@pytest.fixture(scope="module")
def demo():
    lines: list[str] = []
    kb = KnowledgeBase()
    return run_site_demo(kb, check=False, out=lines.append), lines, kb


def test_every_object_and_cell_of_the_extraction_is_in_the_knowledge_base(demo):
    result, _, kb = demo
    by_class = {row["k"].value.split("#")[-1]: int(row["n"].value) for row in kb.query(
        "SELECT ?k (COUNT(?o) AS ?n) WHERE { ?o a ?k . ?o <https://w3id.org/sss/ontology#extractedFrom> ?s } "
        "GROUP BY ?k")}
    objects = result["counts"]["objects"]
    # one observation per object; a piece the segmentation cut off a building is one individual with it
    assert by_class["ObjectObservation"] == sum(objects.values())
    assert 0 < by_class["Building"] == result["individuals"]["Building"] <= objects["building"]
    assert by_class["SpaceCell"] == sum(result["counts"]["space_cells"].values())


def test_the_checks_pass(demo):
    result, lines, _ = demo
    assert result["violations"] == [] and result["rcc8_consistent"]
    assert "consistent" not in result   # HermiT left out here; `sss demo` runs it (tests/test_cli.py)


def test_a_building_reported_checked_has_no_victims_after_the_rules_rerun(demo):
    result, lines, _ = demo
    (variables, before), (_, after) = result["buildings"]
    probability, damage = variables.index("probability"), variables.index("damage")
    # a scan tells damage, not use: an unsearched building the scan shows collapsed is medium (damage,
    # unchecked, daytime), the others low; never "no victims"
    assert {(r[damage].value, r[probability].value) for r in before} <= {
        ("collapsed", "medium"), ("none", "low"), ("medium", "low"), ("not estimated", "low")}
    assert {r[damage].value for r in before} >= {"collapsed", "none"}
    first = {r[0].value: r[probability].value for r in before}
    changed = [(r[0].value, r[probability].value) for r in after if first[r[0].value] != r[probability].value]
    assert len(changed) == 1 and changed[0][1] == "no victims"
    assert any(f"reports {changed[0][0]} checked" in line for line in lines)


def test_the_command_posts_questions_have_answers(demo):
    result, _, _ = demo
    answers = result["answers"]
    unchecked = answers[QUESTIONS[0][0]][1]
    assert len(unchecked) == result["individuals"]["Building"] - 1
    rank = {"medium": 0, "low": 1}
    order = [(rank[r[1].value], float(r[3])) for r in unchecked]
    assert order == sorted(order)   # highest probability first, then nearest first
    cells = answers[QUESTIONS[1][0]][1]
    assert cells and cells[0][2].value == "attention needed" and cells[0][3].value == "yes"
    passable = {r[0].value: r[2].value for r in answers[QUESTIONS[2][0]][1]}
    assert passable["Ground"] == "true" and passable["Building"] == "false"


def test_the_demo_again_on_the_same_knowledge_base_gives_the_same_one(demo):
    _, lines, kb = demo
    quads = len(kb)
    again: list[str] = []
    run_site_demo(kb, check=False, out=again.append)
    assert len(kb) == quads
    assert again[-1].split(" (")[0] == lines[-1].split(" (")[0]


@pytest.mark.slow
def test_the_demo_knowledge_base_exports_as_owl_2_dl_for_protege(demo, tmp_path):
    """The whole demo knowledge base (scan, command post, inferred facts) opens offline in the OWL API.

    HermiT's verdict on the same data is `sss demo`'s own step 6 (tests/test_cli.py).
    """
    import rdflib

    from sss_kb.ontology import owl2_dl_violations

    _, _, kb = demo
    path = tmp_path / "demo.owl"
    path.write_bytes(kb.export("owl"))
    g = rdflib.Graph().parse(path, format="xml")
    assert not list(g.triples((None, rdflib.OWL.imports, None)))
    assert (None, rdflib.URIRef("https://w3id.org/sss/ontology#victimProbability"), None) in g   # inferred, kept
    assert (None, rdflib.RDF.subject, None) not in g                                       # provenance, left out
    assert owl2_dl_violations(path) == []

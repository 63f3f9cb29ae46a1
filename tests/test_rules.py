"""The inference rules: SHACL-AF on Oxigraph, pySHACL and Pellet's SWRL agreeing, provenance, atomic runs."""

import shutil
import signal
import subprocess
import time

import pyoxigraph as ox
import pytest
import rdflib
from conftest import BIN, run_sss

from sss_kb.rules import RuleError, load_rules, rules_graph, run_rules, run_rules_pyshacl
from sss_kb.rules.scenes import input_combinations, rules_scene
from sss_kb.store import KnowledgeBase
from sss_kb.vocab import INFERRED_GRAPH, INFERRED_PROVENANCE_GRAPH, SPARQL_PREFIXES, SSS

SCENE_GRAPH = "https://w3id.org/sss/graph/ingest/rules-scene"

# The paper's Check Victim Probability rule, row by row.
#   Q1 damage above medium, Q2 not yet checked, Q3 residential or public use, Q4 daytime
VICTIM_TRUTH_TABLE = {
    (True, True, True, True): "HighVictimProbability",
    (True, True, True, False): "MediumVictimProbability",
    (True, True, False, True): "MediumVictimProbability",
    (False, True, True, True): "MediumVictimProbability",
    (True, True, False, False): "LowVictimProbability",
    (False, True, True, False): "LowVictimProbability",
    (False, True, False, True): "LowVictimProbability",
    (False, True, False, False): "LowVictimProbability",    # one yes: an unsearched building is never "empty"
    (True, False, True, True): "NoVictims",
    (True, False, True, False): "NoVictims",
    (True, False, False, True): "NoVictims",
    (True, False, False, False): "NoVictims",
    (False, False, True, True): "NoVictims",
    (False, False, True, False): "NoVictims",
    (False, False, False, True): "NoVictims",
    (False, False, False, False): "NoVictims",
}
# the damage update: a light estimate raised by the height lost between scans
DAMAGE_FROM_LOSS = {None: None, 0.05: "LightDamage", 0.15: "MediumDamage", 0.3: "HeavyDamage", 0.6: "Collapsed"}
# the INSARAG matrix as rules_scene lays its worksites out (k = (i // 4) % 6)
TRIAGE_BY_K = ["TriageA", "TriageB", "TriageC", "TriageE", "TriageD", "TriageF"]


def scene_kb(path=None, kb=None, **kw) -> tuple[KnowledgeBase, list[dict]]:
    kb = KnowledgeBase(path) if kb is None else kb
    kb.ensure_ontology()
    nt, buildings = rules_scene(**kw)
    kb.store.load(nt.encode(), format=ox.RdfFormat.N_TRIPLES, to_graph=ox.NamedNode(SCENE_GRAPH))
    return kb, buildings


def values(kb, prop: str) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for row in kb.query(f"SELECT ?s ?o WHERE {{ ?s <{SSS[prop]}> ?o }}"):
        out.setdefault(row["s"].value, []).append(row["o"].value.split("#")[-1])
    return out


def expected_damage(b: dict) -> str | None:
    return b["damage"] or DAMAGE_FROM_LOSS[b["loss"]]


def answers(b: dict, time_of_day: str) -> tuple[bool, bool, bool, bool]:
    return (expected_damage(b) in ("HeavyDamage", "Collapsed"), b["checked"] is not True,
            b["use"] in ("ResidentialBuilding", "SchoolBuilding", "PublicBuilding"), time_of_day == "Daytime")


def inferred_lines(kb) -> dict[str, set[bytes]]:
    return {g: set(kb.store.dump(format=ox.RdfFormat.N_TRIPLES, from_graph=ox.NamedNode(g)).splitlines())
            for g in (INFERRED_GRAPH, INFERRED_PROVENANCE_GRAPH)}


@pytest.mark.parametrize("time_of_day", ["Daytime", "Night"])
def test_victim_probability_follows_the_truth_table(time_of_day, new_kb):
    kb, buildings = scene_kb(kb=new_kb, time=time_of_day)
    run_rules(kb)
    found = values(kb, "victimProbability")
    assert len(buildings) == len(input_combinations()) == 180
    for b in buildings:
        assert found[b["iri"]] == [VICTIM_TRUTH_TABLE[answers(b, time_of_day)]], b


def test_damage_update_raises_the_estimate_and_runs_before_the_victim_rule(new_kb):
    kb, buildings = scene_kb(kb=new_kb)
    run_rules(kb)
    damage = values(kb, "hasDamageLevel")
    for b in buildings:
        assert damage.get(b["iri"]) == ([expected_damage(b)] if expected_damage(b) else None), b
    # a light estimate with 30 % of the height lost is heavy damage, so Q1 says yes
    lost = next(b for b in buildings if b["loss"] == 0.3 and b["checked"] is False
                and b["use"] == "ResidentialBuilding")
    assert values(kb, "victimProbability")[lost["iri"]] == ["HighVictimProbability"]
    stated = kb.query(f"SELECT ?b WHERE {{ GRAPH <{INFERRED_GRAPH}> {{ ?b <{SSS.hasDamageLevel}> ?l }} "
                      f"GRAPH <{SCENE_GRAPH}> {{ ?b <{SSS.hasDamageLevel}> ?m }} }}")
    assert list(stated) == []   # a stated level is never overruled


def test_worksite_triage_follows_the_insarag_matrix(kb):
    nt, _ = rules_scene(48)
    kb.store.load(nt.encode(), format=ox.RdfFormat.N_TRIPLES, to_graph=ox.NamedNode(SCENE_GRAPH))
    kb.update(SPARQL_PREFIXES + """INSERT DATA {
      data:w-stated a sss:Worksite ; sss:rescueEffort sss:SmallRescueEffort ; sss:voidSize sss:BigVoids ;
                    sss:hasTriageCategory sss:TriageF .
      data:w-no-effort a sss:Worksite ; sss:voidSize sss:BigVoids .
      data:w-deceased a sss:Worksite ; sss:rescueEffort sss:SmallRescueEffort ; sss:worksiteStructure data:b9 .
      data:v9 a sss:DeceasedVictim ; sss:victimLocatedIn data:b9 .
      data:w-live-here a sss:Worksite ; sss:rescueEffort sss:LargeRescueEffort .
      data:v10 a sss:LiveVictim ; sss:victimLocatedIn data:w-live-here . }""")
    run_rules(kb)
    triage = values(kb, "hasTriageCategory")
    base = "https://w3id.org/sss/data/rules-scene/worksite-"
    for i in range(0, 48, 4):
        assert triage[f"{base}{i}"] == [TRIAGE_BY_K[(i // 4) % 6]], i
    d = "https://w3id.org/sss/data/"
    assert triage[d + "w-stated"] == ["TriageF"]            # stated by the team: kept, not a second one
    assert d + "w-no-effort" not in triage                  # rescue effort unknown: no category
    assert d + "w-deceased" not in triage                   # no live victim and voids unknown
    assert triage[d + "w-live-here"] == ["TriageB"]         # a live victim in the worksite itself


def test_ugv_passability_by_class(demo_kb, new_kb):
    kb = new_kb
    kb.store.extend(demo_kb.store.quads_for_pattern(None, None, None, None))
    kb.update(SPARQL_PREFIXES + "INSERT DATA { data:tree-1 sss:ugvPassable true }")
    run_rules(kb)
    passable = values(kb, "ugvPassable")
    classes = {row["s"].value: row["c"].value.split("#")[-1] for row in kb.query(
        SPARQL_PREFIXES + "SELECT ?s ?c WHERE { ?s a ?c . ?c rdfs:subClassOf* ?g "
        "VALUES ?g { sss:Ground sss:Building sss:Vegetation sss:OtherObject } }")}
    assert {"Ground", "Vegetation"} <= set(classes.values())
    for s, c in classes.items():
        want = "true" if c == "Ground" or s.endswith("tree-1") else "false"
        assert passable[s] == [want], (s, c)


def test_every_inferred_fact_names_its_rule_and_the_facts_it_came_from(new_kb):
    kb, _ = scene_kb(kb=new_kb, n_buildings=60)
    report = run_rules(kb)
    rules = {r.iri for r in load_rules()}
    facts = kb.graph_size(INFERRED_GRAPH)
    assert facts == report.facts > 0
    rows = list(kb.query(SPARQL_PREFIXES + f"""
        SELECT ?s ?p ?o (COUNT(DISTINCT ?f) AS ?records) (SAMPLE(?rule) AS ?by) (SAMPLE(?why) AS ?because) WHERE {{
          GRAPH <{INFERRED_GRAPH}> {{ ?s ?p ?o }}
          OPTIONAL {{ GRAPH <{INFERRED_PROVENANCE_GRAPH}> {{ ?f rdf:subject ?s ; rdf:predicate ?p ; rdf:object ?o ;
                                                        sss:inferredBy ?rule ; rdfs:comment ?why }} }}
        }} GROUP BY ?s ?p ?o"""))
    assert len(rows) == facts
    for row in rows:
        assert row["records"].value == "1" and row["by"].value in rules and row["because"].value
    # each fact a rule read is a fact of the knowledge base (asserted, or inferred by an earlier rule)
    missing = list(kb.query(SPARQL_PREFIXES + f"""
        SELECT ?in WHERE {{ GRAPH <{INFERRED_PROVENANCE_GRAPH}> {{ ?f prov:wasDerivedFrom ?in .
          ?in rdf:subject ?s ; rdf:predicate ?p ; rdf:object ?o }}
          FILTER NOT EXISTS {{ GRAPH ?g {{ ?s ?p ?o }} FILTER (?g != <{INFERRED_PROVENANCE_GRAPH}>) }} }}"""))
    assert missing == []
    used = kb.query(SPARQL_PREFIXES + f"ASK {{ GRAPH <{INFERRED_PROVENANCE_GRAPH}> {{ ?f sss:inferredBy "
                    "rules:check-victim-probability ; prov:wasDerivedFrom [ rdf:predicate sss:disasterTime ] } }")
    assert bool(used)


def test_a_rerun_starts_over_and_replaces_the_inferred_facts(kb):
    kb.update(SPARQL_PREFIXES + """INSERT DATA { GRAPH <https://w3id.org/sss/graph/ingest/t> {
        data:b1 a sss:ResidentialBuilding ; sss:hasDamageLevel sss:Collapsed ; sss:isChecked false .
        data:scenario a sss:Scenario ; sss:disasterTime sss:Daytime } }""")
    run_rules(kb)
    first = inferred_lines(kb)
    assert values(kb, "victimProbability") == {"https://w3id.org/sss/data/b1": ["HighVictimProbability"]}
    run_rules(kb)
    assert inferred_lines(kb) == first   # the same facts, not a second copy
    kb.update(SPARQL_PREFIXES + """
        DELETE DATA { GRAPH <https://w3id.org/sss/graph/ingest/t> { data:b1 sss:isChecked false } } ;
        INSERT DATA { GRAPH <https://w3id.org/sss/graph/ingest/t> {
          data:b1 sss:isChecked true ; sss:checkedAt "2026-12-13T12:00:00Z"^^xsd:dateTime } }""")
    run_rules(kb)
    assert values(kb, "victimProbability") == {"https://w3id.org/sss/data/b1": ["NoVictims"]}
    assert not any(g.value.startswith(INFERRED_GRAPH + "/staging") for g in kb.store.named_graphs())


def test_a_knowledge_base_on_disk_gets_the_same_facts_written_as_a_difference(tmp_path):
    disk, _ = scene_kb(tmp_path / "kb", n_buildings=40)
    memory, _ = scene_kb(n_buildings=40)
    run_rules(disk), run_rules(memory)
    assert inferred_lines(disk) == inferred_lines(memory)
    change = SPARQL_PREFIXES + f"""DELETE {{ GRAPH ?g {{ ?b sss:isChecked ?c }} }} INSERT {{ GRAPH ?g {{
        ?b sss:isChecked true ; sss:checkedAt "2026-12-13T12:00:00Z"^^xsd:dateTime }} }}
        WHERE {{ GRAPH ?g {{ ?b sss:isChecked ?c }} FILTER (?g = <{SCENE_GRAPH}>) }}"""
    disk.update(change), memory.update(change)
    run_rules(disk), run_rules(memory)
    assert inferred_lines(disk) == inferred_lines(memory)


def test_a_recursive_rule_runs_to_its_fixpoint(tmp_path, kb, monkeypatch):
    rule = tmp_path / "severity.ttl"
    rule.write_text("""@prefix sh: <http://www.w3.org/ns/shacl#> . @prefix sss: <https://w3id.org/sss/ontology#> .
@prefix rules: <https://w3id.org/sss/rules#> .
rules:S a sh:NodeShape ; sh:targetClass sss:DamageLevel ; sh:rule rules:chain .
rules:chain a sh:SPARQLRule ; sh:prefixes rules:prefixes ; sh:construct '''
CONSTRUCT { $this sss:moreSevereThan ?z .
  ?f rdf:subject $this ; rdf:predicate sss:moreSevereThan ; rdf:object ?z ;
     sss:inferredBy rules:chain . }
WHERE { $this sss:moreSevereThan ?y . ?y sss:moreSevereThan ?z .
  FILTER NOT EXISTS { $this sss:moreSevereThan ?z }
  BIND (IRI(CONCAT(STR(data:), "fact/", MD5(CONCAT(STR($this), STR(?z))))) AS ?f) }''' .
""")
    from sss_kb.rules import rule_files

    prefixes = [p for p in rule_files() if p.name == "prefixes.ttl"]
    rules = load_rules(prefixes + [rule])
    from sss_kb.rules import inference

    ran_in, run = [], inference._run
    monkeypatch.setattr(inference, "_run", lambda store, rules: ran_in.append(store) or run(store, rules))
    report = run_rules(kb, rules)
    # its rounds of updates go to a copy: a reader of the store never sees a round's staging graphs
    assert ran_in and all(store is not kb.store for store in ran_in)
    # none < light < medium < heavy < collapsed: 4 stated steps, 6 more pairs in two rounds; a third adds none
    assert report.facts == 6 and report.rounds == 3
    from sss_kb.ontology import merged_graph

    by_pyshacl = run_rules_pyshacl(rdflib.Graph(), merged_graph(), shapes=rules_graph(prefixes + [rule]))
    assert {t for t in by_pyshacl if t[1] == SSS.moreSevereThan} == _rdflib(kb, INFERRED_GRAPH)


def _rdflib(kb, graph) -> set:
    return set(rdflib.Graph().parse(data=kb.store.dump(format=ox.RdfFormat.N_TRIPLES,
                                                       from_graph=ox.NamedNode(graph)), format="nt"))


@pytest.mark.parametrize("text, message", [
    ("rules:S a sh:NodeShape ; sh:targetClass sss:Building ; sh:rule rules:r . rules:r a sh:TripleRule .",
     "not an sh:SPARQLRule"),
    ("rules:S a sh:NodeShape ; sh:rule rules:r . rules:r a sh:SPARQLRule ; sh:construct 'CONSTRUCT {} WHERE {}' .",
     "no sh:targetClass"),
    ("rules:S a sh:NodeShape ; sh:targetClass sss:Building ; sh:rule rules:r . rules:r a sh:SPARQLRule .",
     "no sh:construct"),
    ("rules:S a sh:NodeShape ; sh:targetClass sss:Building ; sh:rule rules:r . rules:r a sh:SPARQLRule ; "
     "sh:construct 'CONSTRUCT { $this <urn:p> 1 } WHERE { }' .", "does not record its facts' provenance"),
    ("rules:S a sh:NodeShape ; sh:targetClass sss:Building ; sh:rule rules:r . rules:r a sh:SPARQLRule ; "
     "sh:construct 'CONSTRUCT { $this <urn:p> 1 } WHERE { $this ?? }' .", "not valid SPARQL"),
    ("rules:S a sh:NodeShape ; sh:targetClass sss:Building ; sh:rule rules:r . rules:r a sh:SPARQLRule ;",
     "not valid Turtle"),
])
def test_a_broken_rule_file_is_refused_with_its_reason(tmp_path, text, message):
    path = tmp_path / "broken.ttl"
    path.write_text("@prefix sh: <http://www.w3.org/ns/shacl#> . @prefix sss: <https://w3id.org/sss/ontology#> . "
                    "@prefix rules: <https://w3id.org/sss/rules#> .\n" + text)
    with pytest.raises(RuleError, match=message):
        load_rules([path])


def _selection() -> str:
    """One building for each branch of each rule (pySHACL parses each rule's query again per focus node)."""
    picks = [c for c in input_combinations() if c["use"] in ("ResidentialBuilding", None)
             and (c["damage"] == "Collapsed" or c["loss"] == 0.15)
             and c["checked"] in (True, None)]
    buildings, _ = rules_scene(combinations=picks, worksites=False)
    nt, _ = rules_scene(24)   # its worksites: every kind of the triage matrix
    worksites = [line for line in nt.splitlines() if "worksite" in line or "victim" in line]
    return buildings + "\n".join(worksites) + "\n"


@pytest.fixture
def prepared_queries(monkeypatch):
    """rdflib prepares each query text once, as its ``prepareQuery`` does for a query run again.

    pySHACL hands rdflib a rule's text once per focus node, and rdflib parses it every time (0.4 s
    each with pyparsing); the evaluation of a prepared query is the same.
    """
    from rdflib.plugins.sparql import processor

    prepared = {}
    query = processor.SPARQLProcessor.query

    def query_once_prepared(self, text, initBindings=None, initNs=None, base=None, DEBUG=False):
        if isinstance(text, str):
            key = (text, base, tuple(sorted((initNs or {}).items())))
            if key not in prepared:
                prepared[key] = processor.translateQuery(processor.parseQuery(text), base, initNs)
            text = prepared[key]
        return query(self, text, initBindings, initNs, base, DEBUG)

    monkeypatch.setattr(processor.SPARQLProcessor, "query", query_once_prepared)
    return prepared


@pytest.mark.slow
def test_pyshacl_infers_the_same_facts_and_provenance(prepared_queries):
    kb = KnowledgeBase()
    kb.ensure_ontology()
    kb.store.load(_selection().encode(), format=ox.RdfFormat.N_TRIPLES, to_graph=ox.NamedNode(SCENE_GRAPH))
    report = run_rules(kb)
    assert {r.label for r in report.rules if r.facts} == {r.label for r in load_rules()}
    ours = _rdflib(kb, INFERRED_GRAPH) | _rdflib(kb, INFERRED_PROVENANCE_GRAPH)
    theirs = set(run_rules_pyshacl(kb.data_graph()))
    assert len(ours) > 150 and ours == theirs
    assert len(prepared_queries) >= len(load_rules())   # pySHACL's queries went through rdflib


@pytest.mark.slow
@pytest.mark.parametrize("time_of_day", ["Daytime", "Night"])
def test_swrl_by_pellet_agrees_wherever_every_input_is_stated(time_of_day):
    from sss_kb.ontology import merged_graph
    from sss_kb.rules.swrl import run_swrl_pellet

    kb, buildings = scene_kb(time=time_of_day, unstated=False, worksites=False)
    run_rules(kb)
    shacl = {b: v[0] for b, v in values(kb, "victimProbability").items()}
    pellet = {b: p.split("#")[-1] for b, p in run_swrl_pellet(merged_graph() + kb.data_graph()).items()}
    assert len(buildings) == 50 and pellet == shacl
    assert {VICTIM_TRUTH_TABLE[answers(b, time_of_day)] for b in buildings} == set(shacl.values())


def test_every_use_class_is_a_stated_subclass_of_its_victim_rule_class():
    """Pellet binds the SWRL class atoms to union-derived types only some of the time."""
    from sss_kb.ontology import merged_graph

    graph = merged_graph()
    rule_class = {"ResidentialOrPublicUseBuilding": ("ResidentialBuilding", "PublicUseBuilding"),
                  "OtherUseBuilding": ("CommercialBuilding", "IndustrialBuilding", "OfficeBuilding")}
    for union, members in rule_class.items():
        for member in members:
            assert (SSS[member], rdflib.RDFS.subClassOf, SSS[union]) in graph, member


@pytest.mark.e2e
def test_sss_rules_list_and_run(tmp_path):
    data = tmp_path / "kb"
    kb, _ = scene_kb(data, n_buildings=30)
    kb.close()
    listed = run_sss("rules", "list", data=data, check=True).stdout
    for rule in load_rules():
        assert rule.label in listed
    out = run_sss("rules", "run", data=data, check=True).stdout
    assert "Check Victim Probability" in out and "30 facts" in out and "inferred" in out
    validated = run_sss("kb", "validate", data=data)
    assert validated.returncode == 0, validated.stdout
    with KnowledgeBase(data) as kb:   # two damage levels for one building: exit 1, naming it
        kb.update(SPARQL_PREFIXES + f"INSERT DATA {{ GRAPH <{SCENE_GRAPH}> {{ "
                  "<https://w3id.org/sss/data/rules-scene/building-0> sss:hasDamageLevel sss:LightDamage } }")
    validated = run_sss("kb", "validate", data=data)
    assert validated.returncode == 1
    assert "rules-scene/building-0" in validated.stdout and "at most one damage level" in validated.stdout


def test_the_api_lists_and_runs_the_rules():
    from fastapi.testclient import TestClient

    from sss_kb.api import create_app

    app = create_app(token="t")
    nt, _ = rules_scene(12)
    app.state.kb.store.load(nt.encode(), format=ox.RdfFormat.N_TRIPLES, to_graph=ox.NamedNode(SCENE_GRAPH))
    client = TestClient(app, headers={"authorization": "Bearer t"})
    listed = client.get("/rules").json()
    assert [r["label"] for r in listed] == [r.label for r in load_rules()]
    ran = client.post("/rules/run").json()
    by_rule = {r["label"]: r["facts"] for r in ran["rules"]}
    assert by_rule["Check Victim Probability"] == 12 and ran["facts"] == sum(by_rule.values())
    answer = client.get("/sparql", params={"query": f"SELECT (COUNT(*) AS ?n) WHERE {{ GRAPH <{INFERRED_GRAPH}> "
                                                    f"{{ ?b <{SSS.victimProbability}> ?p }} }}"},
                        headers={"Accept": "application/sparql-results+json"}).json()
    assert answer["results"]["bindings"][0]["n"]["value"] == "12"


@pytest.mark.slow
@pytest.mark.e2e
def test_a_rules_run_killed_halfway_leaves_the_last_complete_inference(tmp_path):
    data = tmp_path / "kb"
    kb, _ = scene_kb(data, n_buildings=800)
    run_rules(kb)
    before = inferred_lines(kb)
    # every unchecked building checked: the next run changes most victim probabilities
    kb.update(SPARQL_PREFIXES + f"""DELETE {{ GRAPH ?g {{ ?b sss:isChecked false }} }} INSERT {{ GRAPH ?g {{
        ?b sss:isChecked true ; sss:checkedAt "2026-12-13T12:00:00Z"^^xsd:dateTime }} }}
        WHERE {{ GRAPH ?g {{ ?b sss:isChecked false }} FILTER (?g = <{SCENE_GRAPH}>) }}""")
    kb.close()
    measure = tmp_path / "measure"
    shutil.copytree(data, measure)
    started = time.perf_counter()
    run_sss("rules", "run", data=measure, check=True)
    whole = time.perf_counter() - started
    seen, killed = [], 0
    # kills spread over the run; more than two, since a run beside other work may be faster than the one timed
    for fraction in (0.25, 0.5, 0.75, 0.95):
        proc = subprocess.Popen([str(BIN / "sss"), "--data", str(data), "rules", "run"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(whole * fraction)
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
            killed += 1
        proc.wait()
        with KnowledgeBase(data) as kb:
            seen.append(inferred_lines(kb))
    run_sss("rules", "run", data=data, check=True)
    with KnowledgeBase(data) as kb:
        after = inferred_lines(kb)
    assert after != before and killed >= 2
    for i, state in enumerate(seen):
        assert state in (before, after), f"a kill at {i} left part of a run's facts"

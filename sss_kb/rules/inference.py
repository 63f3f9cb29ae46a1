"""The SHACL-AF inference rules of ``rules/inference/``, run to a fixpoint on Oxigraph.

Each rule is an ``sh:SPARQLRule`` of a node shape: a CONSTRUCT over the focus
nodes ``$this`` of the shape's ``sh:targetClass``. Shapes run in ascending
``sh:order`` (the damage update before the victim probability that reads it),
and each shape's rules repeat until they add nothing, as pySHACL runs them with
``iterate_rules``. The rules see the asserted facts, the ontology and what the
run has inferred so far, never the facts of an earlier run: every run starts
over, so a fact whose inputs changed (a building now checked) is inferred anew.

A rule writes, beside each fact it infers, the fact reified (``rdf:subject``,
``rdf:predicate``, ``rdf:object``) with ``sss:inferredBy`` (the rule),
``rdfs:comment`` (why) and ``prov:wasDerivedFrom`` the reified facts it read.
The type ``rdf:Statement`` is left to RDFS, which gives it by the domain of
``rdf:subject``: stated, it was a sixth of the triples a run writes. The facts go to the
inferred graph and these records to its provenance graph; both replace the
previous run's in one transaction, so a run killed halfway leaves the last
complete inference in place.
"""

from __future__ import annotations

import threading
import time
import uuid
from dataclasses import dataclass, field

import pyoxigraph as ox
from rdflib import BNode, Graph

from ..vocab import INFERRED_GRAPH, INFERRED_PROVENANCE_GRAPH, SSS, STAGING_GRAPH_BASE
from .loading import _PREFIX, Rule, RuleError, load_rules, rules_graph

STAGING_BASE = INFERRED_GRAPH + "/staging/"
MAX_ITERATIONS = 100   # a shape's rules that still add facts after this many rounds do not terminate

_RUN = threading.Lock()   # one run at a time: a run drops the staging graphs it finds


@dataclass
class RuleCount:
    """What one rule inferred in a run."""

    rule: str
    label: str
    facts: int


@dataclass
class InferenceReport:
    """A run of the rules: facts per rule, the provenance records, rounds and time."""

    rules: list[RuleCount] = field(default_factory=list)
    provenance: int = 0
    rounds: int = 0
    seconds: float = 0.0

    @property
    def facts(self) -> int:
        """The inferred facts of every rule."""
        return sum(r.facts for r in self.rules)

    def text(self) -> str:
        """The report as `sss rules run` prints it."""
        lines = [f"  {r.label:<26} {r.facts:>8} facts" for r in self.rules]
        lines.append(f"inferred {self.facts} facts with {self.provenance} provenance triples "
                     f"in {self.rounds} rounds, {self.seconds:.2f} s")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """The report as JSON, the body of ``POST /rules/run``."""
        return {"rules": [r.__dict__ for r in self.rules], "facts": self.facts, "provenance": self.provenance,
                "rounds": self.rounds, "seconds": round(self.seconds, 3)}


def run_rules(kb, rules: list[Rule] | None = None) -> InferenceReport:
    """Infer with the rules to their fixpoint, and replace the inferred graph and its provenance.

    Parameters
    ----------
    kb : sss_kb.store.KnowledgeBase
        Read (asserted facts and ontology) and written (the inferred graphs, in one transaction).
    rules : list of Rule, optional
        :func:`load_rules` when None.

    Returns
    -------
    report : InferenceReport

    Raises
    ------
    RuleError
        A shape's rules that still add facts after ``MAX_ITERATIONS`` rounds.

    Examples
    --------
    >>> from sss_kb.store import KnowledgeBase
    >>> kb = KnowledgeBase()
    >>> _ = kb.ensure_ontology()
    >>> kb.update('''PREFIX sss: <https://w3id.org/sss/ontology#>
    ... INSERT DATA { <urn:b1> a sss:ResidentialBuilding ; sss:hasDamageLevel sss:Collapsed ; sss:isChecked false .
    ...               <urn:s> a sss:Scenario ; sss:disasterTime sss:Daytime }''')
    >>> report = run_rules(kb)
    >>> [(r.label, r.facts) for r in report.rules if r.facts]
    [('UGV Passability', 1), ('Check Victim Probability', 1)]
    >>> [row["p"].value for row in kb.query('SELECT ?p WHERE { <urn:b1> '
    ...     '<https://w3id.org/sss/ontology#victimProbability> ?p }')]
    ['https://w3id.org/sss/ontology#HighVictimProbability']
    """
    rules = load_rules() if rules is None else rules
    with _RUN, kb.writing():
        if kb.path is None and not any(_recursive(shape) for shape in _shapes(rules)):
            return _run(kb.store, rules)   # one SPARQL Update request: one transaction
        # Oxigraph on disk writes a large transaction slowly (bench/rules.py), and rules that read what
        # they infer take rounds of updates, whose staging graphs a reader of the store would see: infer
        # in a copy in memory, then write only what changed, in one transaction
        started = time.perf_counter()
        scratch = ox.Store()
        for graph in kb.store.named_graphs():
            if graph.value != INFERRED_GRAPH and not graph.value.startswith((INFERRED_GRAPH + "/", STAGING_GRAPH_BASE)):
                scratch.load(kb.store.dump(format=ox.RdfFormat.N_TRIPLES, from_graph=graph),
                             format=ox.RdfFormat.N_TRIPLES, to_graph=graph)
        scratch.load(kb.store.dump(format=ox.RdfFormat.N_TRIPLES, from_graph=ox.DefaultGraph()),
                     format=ox.RdfFormat.N_TRIPLES)
        report = _run(scratch, rules)
        _write_changes(kb.store, scratch, (INFERRED_GRAPH, INFERRED_PROVENANCE_GRAPH))
        report.seconds = time.perf_counter() - started
        return report


def _graph_lines(store: ox.Store, graph: str) -> set[bytes]:
    name = ox.NamedNode(graph)
    if not store.contains_named_graph(name):
        return set()
    return set(store.dump(format=ox.RdfFormat.N_TRIPLES, from_graph=name).splitlines())


def _write_changes(store: ox.Store, source: ox.Store, graphs: tuple[str, ...]) -> None:
    """Make each of ``graphs`` in ``store`` what it is in ``source``, deleting and inserting only the
    difference, in one SPARQL Update (one transaction)."""
    ops = []
    for graph in graphs:
        old, new = _graph_lines(store, graph), _graph_lines(source, graph)
        gone, added = old - new, new - old
        if any(b"_:" in line for line in gone):   # DELETE DATA takes no blank nodes
            ops.append(f"DROP SILENT GRAPH <{graph}>")
            gone, added = set(), new
        for verb, lines in (("DELETE", gone), ("INSERT", added)):
            if lines:
                body = b"\n".join(lines).decode("utf-8")
                ops.append(f"{verb} DATA {{ GRAPH <{graph}> {{\n{body}\n}} }}")
    if ops:
        store.update(" ;\n".join(ops))


def _shapes(rules: list[Rule]) -> list[list[Rule]]:
    """The rules by shape, in their order."""
    return [[r for r in rules if r.shape == s] for s in dict.fromkeys(r.shape for r in rules)]


def _recursive(rules: list[Rule]) -> bool:
    """Whether rules of one shape may read what they infer, so that one round need not reach the fixpoint."""
    read = set().union(*(r.reads for r in rules))
    return None in read or bool(set().union(*(r.writes for r in rules)) & read)


def _prologue(rules: list[Rule]) -> str:
    """The PREFIX lines of all the rules, once: Oxigraph reads a prologue only at the head of a request."""
    declared: dict[str, str] = {}
    for rule in rules:
        for prefix, namespace in _PREFIX.findall(rule.construct):
            if declared.setdefault(prefix, namespace) != namespace:
                raise RuleError(f"rules declare the prefix {prefix}: as both <{declared[prefix]}> and <{namespace}>")
    return "".join(f"PREFIX {p}: <{ns}>\n" for p, ns in declared.items())


def _size(store: ox.Store, graph: str) -> int:
    return int(next(iter(store.query(f"SELECT (COUNT(*) AS ?n) WHERE {{ GRAPH <{graph}> {{ ?s ?p ?o }} }}")))[0].value)


def _run(store: ox.Store, rules: list[Rule]) -> InferenceReport:
    started = time.perf_counter()
    for name in store.named_graphs():   # left by a run that was killed
        if name.value.startswith(STAGING_BASE):
            store.remove_graph(name)
    shapes = _shapes(rules)
    asserted = [g.value for g in store.named_graphs() if g.value != INFERRED_GRAPH
                and not g.value.startswith((INFERRED_GRAPH + "/", STAGING_GRAPH_BASE))]
    report = InferenceReport()
    run = uuid.uuid4().hex
    # USING names graphs only: facts in the default graph are read through a copy, made and dropped in the run
    default = f"{STAGING_BASE}{run}/default"
    copy, drop = [], []
    if bool(store.query("ASK { ?s ?p ?o }")):   # the default graph alone
        asserted.append(default)
        copy, drop = [f"ADD DEFAULT TO <{default}>"], [f"DROP SILENT GRAPH <{default}>"]
    if not any(_recursive(s) for s in shapes):
        # one round per shape: the whole run is one SPARQL Update request, one transaction, with no copy
        facts, prov = INFERRED_GRAPH, INFERRED_PROVENANCE_GRAPH
        ops = copy + [f"DROP SILENT GRAPH <{facts}>", f"DROP SILENT GRAPH <{prov}>"]
        ops += [r.oxigraph_update(facts, prov, asserted + [facts], prologue=False) for s in shapes for r in s]
        store.update(_prologue(rules) + " ;\n".join(ops + drop))
        report.rounds = len(shapes)
    else:
        facts, prov = f"{STAGING_BASE}{run}/facts", f"{STAGING_BASE}{run}/provenance"
        if copy:
            store.update(copy[0])
        for shape_rules in shapes:
            recursive = _recursive(shape_rules)
            size = _size(store, facts)
            for _ in range(MAX_ITERATIONS):
                report.rounds += 1
                for rule in shape_rules:
                    store.update(rule.oxigraph_update(facts, prov, asserted + [facts]))
                size, before = _size(store, facts), size
                if size == before or not recursive:
                    break
            else:
                raise RuleError(f"the rules of <{shape_rules[0].shape}> still add facts after {MAX_ITERATIONS} rounds")
        store.update(f"DROP SILENT GRAPH <{INFERRED_GRAPH}> ;\nDROP SILENT GRAPH <{INFERRED_PROVENANCE_GRAPH}> ;\n"
                     f"ADD SILENT <{facts}> TO <{INFERRED_GRAPH}> ;\n"
                     f"ADD SILENT <{prov}> TO <{INFERRED_PROVENANCE_GRAPH}> ;\n"
                     f"DROP SILENT GRAPH <{facts}> ;\nDROP SILENT GRAPH <{prov}>" + "".join(" ;\n" + d for d in drop))
    counted = {row[0].value: int(row[1].value) for row in store.query(
        f"SELECT ?rule (COUNT(DISTINCT ?fact) AS ?n) WHERE {{ GRAPH <{INFERRED_PROVENANCE_GRAPH}> "
        f"{{ ?fact <{SSS.inferredBy}> ?rule }} }} GROUP BY ?rule")}
    report.rules = [RuleCount(r.iri, r.label, counted.get(r.iri, 0)) for r in rules]
    report.provenance = _size(store, INFERRED_PROVENANCE_GRAPH)
    report.seconds = time.perf_counter() - started
    return report


def run_rules_pyshacl(data: Graph, ontology: Graph | None = None, shapes: Graph | None = None) -> Graph:
    """The same rules run by pySHACL's SHACL-AF engine: the baseline, and the check that both agree.

    Parameters
    ----------
    data : rdflib.Graph
        The asserted facts (not modified).
    ontology : rdflib.Graph, optional
        Mixed into the data, so ``sh:targetClass`` reaches subclasses; the merged SSS ontology when None.
    shapes : rdflib.Graph, optional
        :func:`rules_graph` when None.

    Returns
    -------
    inferred : rdflib.Graph
        The facts and provenance records the rules added.

    Examples
    --------
    >>> from rdflib import URIRef
    >>> data = Graph().parse(format="turtle", data="@prefix sss: <https://w3id.org/sss/ontology#> . "
    ...                      "<urn:ground> a sss:Ground .")
    >>> inferred = run_rules_pyshacl(data, ontology=Graph())   # no subclasses needed here
    >>> [o.toPython() for o in inferred.objects(URIRef("urn:ground"), URIRef(SSS.ugvPassable))]
    [True]
    """
    import pyshacl

    if ontology is None:
        from ..ontology import merged_graph

        ontology = merged_graph()
    shapes = rules_graph() if shapes is None else shapes
    expanded = pyshacl.shacl_rules(data, shacl_graph=shapes, ont_graph=ontology, inference=None,
                                   iterate_rules=True, advanced=True)
    inferred = Graph()
    for row in expanded:   # a Dataset yields quads
        triple = tuple(row[:3])
        if any(isinstance(term, BNode) for term in triple):   # the ontology's axioms, copied in by pySHACL
            continue
        if triple not in data and triple not in ontology:
            inferred.add(triple)
    return inferred


__all__ = ["InferenceReport", "RuleCount", "run_rules", "run_rules_pyshacl"]

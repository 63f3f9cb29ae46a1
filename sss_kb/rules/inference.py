"""The SHACL-AF inference rules of ``rules/inference/``, run to a fixpoint on Oxigraph.

Each rule is an ``sh:SPARQLRule`` of a node shape: a CONSTRUCT over the focus
nodes ``$this`` of the shape's ``sh:targetClass``. Shapes run in ascending
``sh:order`` (the damage update before the victim probability that reads it),
and each shape's rules repeat until they add nothing, as pySHACL runs them with
``iterate_rules``. The rules see the asserted facts, the ontology and what the
run has inferred so far, never the facts of an earlier run: every run starts
over, so a fact whose inputs changed (a building now checked) is inferred anew.

A rule writes, beside each fact it infers, the fact reified as an
``rdf:Statement`` with ``sss:inferredBy`` (the rule), ``rdfs:comment`` (why)
and ``prov:wasDerivedFrom`` the reified facts it read. The facts go to the
inferred graph and these records to its provenance graph; both replace the
previous run's in one transaction, so a run killed halfway leaves the last
complete inference in place.
"""

from __future__ import annotations

import functools
import re
import threading
import time
import uuid
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import pyoxigraph as ox
from rdflib import RDF, RDFS, BNode, Graph, URIRef, Variable
from rdflib.namespace import SH

from ..vocab import INFERRED_GRAPH, INFERRED_PROVENANCE_GRAPH, SSS

STAGING_BASE = INFERRED_GRAPH + "/staging/"
MAX_ITERATIONS = 100   # a shape's rules that still add facts after this many rounds do not terminate

_RUN = threading.Lock()   # one run at a time: a run drops the staging graphs it finds
SSS_INFERRED_BY = URIRef(SSS.inferredBy)
_RDF_TYPE = ox.NamedNode(str(RDF.type))
_STATEMENT = ox.NamedNode(str(RDF.Statement))
_THIS = re.compile(r"\$this\b")
_WHERE = re.compile(r"\bWHERE\s*\{", re.IGNORECASE)
_PREFIX = re.compile(r"^PREFIX (\S*): <([^>]*)>$", re.MULTILINE)


class RuleError(ValueError):
    """A rule file that is not a runnable SHACL-AF SPARQL rule."""


@dataclass(frozen=True)
class Rule:
    """One ``sh:SPARQLRule``: its IRI and label, its shape's targets and order, and its CONSTRUCT query."""

    iri: str
    label: str
    shape: str
    order: float
    targets: tuple[str, ...]
    construct: str   # with its PREFIX declarations, $this unbound
    writes: frozenset = frozenset()   # the predicates of the facts it infers (not of their provenance)
    reads: frozenset = frozenset()    # the predicates its WHERE matches, outside NOT EXISTS; None for a variable
    fact_template: str = ""           # the CONSTRUCT template's triples that are inferred facts
    provenance_template: str = ""     # and those about the reified rdf:Statement nodes

    def _focused_where(self) -> tuple[str, str]:
        body = _THIS.sub("?this", self.construct)
        found = _WHERE.search(body)
        if found is None:   # checked by load_rules
            raise RuleError(f"rule <{self.iri}> has no WHERE clause")
        targets = " ".join(f"<{t}>" for t in self.targets)
        focus = (f"\n  {{ SELECT DISTINCT ?this WHERE {{ VALUES ?sssTarget {{ {targets} }} "
                 f"?this a/<{RDFS.subClassOf}>* ?sssTarget }} }}")
        prologue = body[:body.upper().index("CONSTRUCT")]
        return prologue, "WHERE {" + focus + body[found.end():]

    def oxigraph_query(self) -> str:
        """The CONSTRUCT over every focus node at once: ``$this`` bound to each instance of the targets."""
        prologue, where = self._focused_where()
        return f"{prologue}CONSTRUCT {{\n{self.fact_template}\n{self.provenance_template}\n}}\n{where}"

    def oxigraph_update(self, facts: str, provenance: str, reads: list[str], *, prologue: bool = True) -> str:
        """The rule as one SPARQL Update: its facts into graph ``facts``, their provenance into ``provenance``,
        reading the union of the graphs ``reads`` (USING); without its PREFIX lines when not ``prologue``."""
        own, where = self._focused_where()
        using = "".join(f"USING <{g}>\n" for g in reads)
        return (f"{own if prologue else ''}INSERT {{\n  GRAPH <{facts}> {{\n{self.fact_template}\n  }}\n"
                f"  GRAPH <{provenance}> {{\n{self.provenance_template}\n  }}\n}}\n{using}{where}")


def rule_files() -> list[Path]:
    """The installed ``rules/inference/*.ttl``, sorted by name.

    Returns
    -------
    paths : list of Path

    Examples
    --------
    >>> [p.name for p in rule_files()]   # doctest: +NORMALIZE_WHITESPACE
    ['damage-update.ttl', 'prefixes.ttl', 'ugv-passability.ttl', 'victim-probability.ttl',
     'worksite-triage.ttl']
    """
    folder = Path(str(resources.files("sss_kb.rule_files"))) / "inference"
    return sorted(folder.glob("*.ttl"))


def rules_graph(paths: list[Path] | None = None) -> Graph:
    """The SHACL-AF rule files merged into one shapes graph, as pySHACL reads them.

    Parameters
    ----------
    paths : list of Path, optional
        Turtle files; :func:`rule_files` when None.

    Returns
    -------
    graph : rdflib.Graph

    Examples
    --------
    >>> from rdflib.namespace import SH
    >>> len(set(rules_graph().subjects(RDF.type, SH.SPARQLRule)))
    4
    """
    graph = Graph()
    for path in paths if paths is not None else rule_files():
        try:
            graph.parse(path, format="turtle")
        except Exception as exc:   # rdflib raises several kinds for bad Turtle
            raise RuleError(f"{path}: not valid Turtle: {exc}") from None
    return graph


def _prefix_lines(graph: Graph, rule: URIRef) -> str:
    lines = []
    for declarations in graph.objects(rule, SH.prefixes):
        for decl in graph.objects(declarations, SH.declare):
            prefix, namespace = graph.value(decl, SH.prefix), graph.value(decl, SH.namespace)
            lines.append(f"PREFIX {prefix}: <{namespace}>")
    return "\n".join(sorted(set(lines)))


def _iris(term) -> set:
    """The IRIs of a predicate or property path; None stands for a variable (any predicate)."""
    from rdflib.paths import Path as PropertyPath

    if isinstance(term, URIRef):
        return {str(term)}
    if isinstance(term, PropertyPath):
        parts = getattr(term, "args", None) or [getattr(term, "path", None) or getattr(term, "arg", None)]
        return set().union(*(_iris(part) for part in parts))
    return {None}


def _reads_and_writes(construct: str, iri: str) -> tuple[frozenset, frozenset, str, str]:
    """The predicates a rule reads (positively: NOT EXISTS only keeps it from firing) and those it infers,
    and its CONSTRUCT template split into the facts and their provenance."""
    from rdflib.plugins.sparql import prepareQuery
    from rdflib.plugins.sparql.parserutils import CompValue

    try:
        algebra = prepareQuery(_THIS.sub("?this", construct)).algebra
    except Exception as exc:   # pyparsing's errors and rdflib's own
        raise RuleError(f"rule <{iri}>: the CONSTRUCT is not valid SPARQL: {exc}") from None
    reads: set = set()

    def walk(node) -> None:
        if isinstance(node, CompValue):
            if node.name == "Builtin_NOTEXISTS":
                return
            if node.name == "BGP":
                for triple in node["triples"]:
                    reads.update(_iris(triple[1]))
            for value in node.values():
                walk(value)
        elif isinstance(node, (list, tuple)):
            for value in node:
                walk(value)

    walk(algebra["p"])
    template = algebra["template"]
    statements = {s for s, p, o in template if p == RDF.type and o == RDF.Statement}
    if not any(p == SSS_INFERRED_BY and o == URIRef(iri) for s, p, o in template if s in statements):
        raise RuleError(f"rule <{iri}> does not record its facts' provenance: its CONSTRUCT needs a reified "
                        f"rdf:Statement per fact with sss:inferredBy <{iri}>")
    facts = [t for t in template if t[0] not in statements]
    prov = [t for t in template if t[0] in statements]
    text = [" ".join("?" + str(term) if isinstance(term, Variable) else term.n3() for term in t) + " ."
            for t in facts + prov]
    return (frozenset(reads), frozenset(str(p) for s, p, o in facts),
            "\n".join(text[:len(facts)]), "\n".join(text[len(facts):]))


def load_rules(paths: list[Path] | None = None) -> list[Rule]:
    """The SPARQL rules of the rule files, in the order they run.

    Parameters
    ----------
    paths : list of Path, optional
        Turtle files; :func:`rule_files` when None.

    Returns
    -------
    rules : list of Rule
        Sorted by their shape's ``sh:order``, then shape and rule IRI.

    Raises
    ------
    RuleError
        A rule without a CONSTRUCT with a WHERE clause, or a shape without ``sh:targetClass``.

    Examples
    --------
    >>> [(r.order, r.label) for r in load_rules()]   # doctest: +NORMALIZE_WHITESPACE
    [(0.0, 'Update Damage Level'), (0.0, 'UGV Passability'), (1.0, 'Check Victim Probability'),
     (2.0, 'Worksite Triage')]
    """
    paths = rule_files() if paths is None else paths
    return list(_load_rules(tuple((Path(p), Path(p).stat().st_mtime_ns) for p in paths)))


@functools.lru_cache(maxsize=8)
def _load_rules(files: tuple[tuple[Path, int], ...]) -> tuple[Rule, ...]:
    """The rules of the files, parsed once per modification time (SPARQL parsing takes most of a second)."""
    graph = rules_graph([path for path, _ in files])
    rules = []
    for shape, node in graph.subject_objects(SH.rule):
        if (node, RDF.type, SH.SPARQLRule) not in graph:
            raise RuleError(f"rule <{node}> of <{shape}> is not an sh:SPARQLRule (the only kind SSS runs)")
        construct = graph.value(node, SH.construct)
        if construct is None or _WHERE.search(str(construct)) is None:
            raise RuleError(f"rule <{node}> has no sh:construct with a WHERE clause")
        targets = tuple(sorted(str(t) for t in graph.objects(shape, SH.targetClass)))
        if not targets:
            raise RuleError(f"shape <{shape}> of rule <{node}> has no sh:targetClass")
        order = graph.value(shape, SH.order)
        text = _prefix_lines(graph, node) + "\n" + str(construct)
        reads, writes, fact_template, provenance_template = _reads_and_writes(text, str(node))
        rules.append(Rule(iri=str(node), label=str(graph.value(node, RDFS.label) or node), shape=str(shape),
                          order=float(order) if order is not None else 0.0, targets=targets,
                          construct=text, reads=reads, writes=writes, fact_template=fact_template,
                          provenance_template=provenance_template))
    return tuple(sorted(rules, key=lambda r: (r.order, r.shape, r.iri)))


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


def split_provenance(triples) -> tuple[set, set]:
    """Split a rule's output into the inferred facts and the triples about reified ``rdf:Statement`` nodes.

    Parameters
    ----------
    triples : iterable of pyoxigraph.Triple or rdflib triples

    Returns
    -------
    facts, provenance : set, set

    Examples
    --------
    >>> b, s = ox.NamedNode("urn:b"), ox.NamedNode("urn:fact")
    >>> p = ox.NamedNode("https://w3id.org/sss/ontology#isChecked")
    >>> facts, prov = split_provenance([ox.Triple(b, p, ox.Literal(True)), ox.Triple(s, _RDF_TYPE, _STATEMENT)])
    >>> len(facts), len(prov)
    (1, 1)
    """
    triples = list(triples)
    if triples and not isinstance(triples[0], ox.Triple):
        statements = {s for s, p, o in triples if p == RDF.type and o == RDF.Statement}
        subject = 0
    else:
        statements = {t.subject for t in triples if t.predicate == _RDF_TYPE and t.object == _STATEMENT}
        subject = "subject"
    facts, prov = set(), set()
    for t in triples:
        (prov if (t[0] if subject == 0 else t.subject) in statements else facts).add(t)
    return facts, prov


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
    with _RUN:
        if kb.path is None:
            return _run(kb.store, rules)
        # Oxigraph on disk writes a large transaction slowly (about 14,000 quads per second on 2 cores):
        # infer in a copy in memory, then write only what changed, in one transaction
        started = time.perf_counter()
        scratch = ox.Store()
        for graph in kb.store.named_graphs():
            if graph.value != INFERRED_GRAPH and not graph.value.startswith(INFERRED_GRAPH + "/"):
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
    shapes = [[r for r in rules if r.shape == s] for s in dict.fromkeys(r.shape for r in rules)]
    asserted = [g.value for g in store.named_graphs()
                if g.value != INFERRED_GRAPH and not g.value.startswith(INFERRED_GRAPH + "/")]
    report = InferenceReport()
    run = uuid.uuid4().hex
    # USING names graphs only: facts in the default graph are read through a copy, made and dropped in the run
    default = f"{STAGING_BASE}{run}/default"
    copy, drop = [], []
    if next(iter(store.quads_for_pattern(None, None, None, ox.DefaultGraph())), None) is not None:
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


__all__ = ["InferenceReport", "Rule", "RuleCount", "RuleError", "load_rules", "rule_files", "rules_graph",
           "run_rules", "run_rules_pyshacl", "split_provenance"]

"""The SHACL-AF rule files of ``rules/inference/``, read into rules that Oxigraph can run.

Each rule is an ``sh:SPARQLRule`` of a node shape: a CONSTRUCT over the focus nodes ``$this`` of the
shape's ``sh:targetClass``. A rule becomes one SPARQL Update over every focus node at once; its
template is split into the facts it infers and their provenance records, and its SPARQL algebra
tells which predicates it reads and writes, so that the runner knows whether one round reaches
the fixpoint.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from rdflib import RDF, RDFS, Graph, URIRef, Variable
from rdflib.namespace import SH

from ..vocab import SSS

SSS_INFERRED_BY = URIRef(SSS.inferredBy)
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
    provenance_template: str = ""     # and those about the reified statements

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


def prefix_lines(graph: Graph, node) -> str:
    """The SPARQL PREFIX lines that a SHACL node's ``sh:prefixes`` declare (``sh:declare``), sorted, one per line."""
    lines = set()
    for declarations in graph.objects(node, SH.prefixes):
        for decl in graph.objects(declarations, SH.declare):
            lines.add(f"PREFIX {graph.value(decl, SH.prefix)}: <{graph.value(decl, SH.namespace)}>")
    return "\n".join(sorted(lines))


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
    # a reified statement is the subject of rdf:subject (RDFS gives it the type rdf:Statement)
    statements = {s for s, p, o in template if p == RDF.subject}
    if not any(p == SSS_INFERRED_BY and o == URIRef(iri) for s, p, o in template if s in statements):
        raise RuleError(f"rule <{iri}> does not record its facts' provenance: its CONSTRUCT needs a reified "
                        f"statement (rdf:subject, rdf:predicate, rdf:object) per fact with sss:inferredBy <{iri}>")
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
        text = prefix_lines(graph, node) + "\n" + str(construct)
        reads, writes, fact_template, provenance_template = _reads_and_writes(text, str(node))
        rules.append(Rule(iri=str(node), label=str(graph.value(node, RDFS.label) or node), shape=str(shape),
                          order=float(order) if order is not None else 0.0, targets=targets,
                          construct=text, reads=reads, writes=writes, fact_template=fact_template,
                          provenance_template=provenance_template))
    return tuple(sorted(rules, key=lambda r: (r.order, r.shape, r.iri)))


__all__ = ["Rule", "RuleError", "load_rules", "rule_files", "rules_graph"]

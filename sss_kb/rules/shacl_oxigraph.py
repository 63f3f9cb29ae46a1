"""The SHACL shapes of ``rules/shapes.ttl`` as SPARQL queries on Oxigraph, one per constraint.

pySHACL validates an ingested site at a few thousand triples per second; the same shapes, each
constraint compiled to one SELECT over every focus node at once, run in Oxigraph in well under a
second. The compiler knows the SHACL Core components the shapes use and refuses any other, so no
constraint is ever skipped unnoticed. ``tests/test_rules.py`` checks that it reports the same focus
nodes and paths as pySHACL.

Targets and ``sh:class`` read ``rdf:type/rdfs:subClassOf*`` over the store's graphs, the ontology's
among them, as pySHACL does with the ontology mixed into the data.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass

import pyoxigraph as ox
from rdflib import RDF, Graph, Literal, URIRef
from rdflib.collection import Collection
from rdflib.namespace import SH

from ..vocab import INFERRED_PROVENANCE_GRAPH, STAGING_GRAPH_BASE
from .loading import prefix_lines
from .shacl import Violation, shapes_path

_TYPE = "<http://www.w3.org/1999/02/22-rdf-syntax-ns#type>/<http://www.w3.org/2000/01/rdf-schema#subClassOf>*"
_THIS = re.compile(r"\$this\b")
_SELECT = re.compile(r"^\s*SELECT\s+\$this\s+WHERE\s*\{(.*)\}\s*$", re.IGNORECASE | re.DOTALL)

# the components compiled below; any other in a shape is refused
_NODE_KEYS = {RDF.type, SH.targetClass, SH.targetSubjectsOf, SH.targetObjectsOf, SH.property, SH.message,
              SH["class"], SH["not"], SH["or"], SH.sparql, URIRef("http://www.w3.org/2000/01/rdf-schema#label")}
_PROPERTY_KEYS = {SH.path, SH.minCount, SH.maxCount, SH.datatype, SH["in"], SH["class"], SH.minInclusive,
                  SH.maxInclusive, SH.minExclusive, SH.maxExclusive, SH.lessThanOrEquals, SH.hasValue, SH.message}


class ShapeError(ValueError):
    """A shape that uses a SHACL feature this compiler does not know."""


@dataclass(frozen=True)
class Check:
    """One compiled constraint: a SELECT of the focus nodes (``?this``) that violate it."""

    shape: str
    path: str | None
    message: str
    query: str


def _term(node) -> str:
    return node.n3()


def _focus(g: Graph, shape) -> str:
    parts = [f"{{ ?this {_TYPE} {_term(c)} }}" for c in g.objects(shape, SH.targetClass)]
    parts += [f"{{ ?this {_term(p)} ?sssAny }}" for p in g.objects(shape, SH.targetSubjectsOf)]
    parts += [f"{{ ?sssAny {_term(p)} ?this }}" for p in g.objects(shape, SH.targetObjectsOf)]
    if not parts:
        raise ShapeError(f"shape <{shape}> has no target this compiler knows (sh:targetClass, "
                         f"sh:targetSubjectsOf, sh:targetObjectsOf)")
    return "{ SELECT DISTINCT ?this WHERE { " + " UNION ".join(parts) + " } }"


def _property_checks(g: Graph, prop, path: str) -> list[tuple[str, str]]:
    """(WHERE body after the focus, default message) per constraint of a property shape."""
    unknown = set(g.predicates(prop)) - _PROPERTY_KEYS
    if unknown:
        raise ShapeError(f"property shape on {path} uses {', '.join(sorted(map(str, unknown)))}: not compiled")
    p = path
    out = []
    for n in g.objects(prop, SH.maxCount):
        out.append((f"?this {p} ?v }} GROUP BY ?this HAVING (COUNT(DISTINCT ?v) > {int(n)})",
                    f"more than {int(n)} value(s) of {p}"))
    for n in g.objects(prop, SH.minCount):
        out.append((f"OPTIONAL {{ ?this {p} ?v }} }} GROUP BY ?this HAVING (COUNT(DISTINCT ?v) < {int(n)})",
                    f"fewer than {int(n)} value(s) of {p}"))
    for d in g.objects(prop, SH.datatype):
        out.append((f"?this {p} ?v FILTER (!isLiteral(?v) || datatype(?v) != {_term(d)}) }}",
                    f"a value of {p} is not a {d}"))
    for lst in g.objects(prop, SH["in"]):
        allowed = ", ".join(_term(x) for x in Collection(g, lst))
        out.append((f"?this {p} ?v FILTER (?v NOT IN ({allowed})) }}", f"a value of {p} is not one of {allowed}"))
    for c in g.objects(prop, SH["class"]):
        out.append((f"?this {p} ?v FILTER NOT EXISTS {{ ?v {_TYPE} {_term(c)} }} }}",
                    f"a value of {p} is not a {c}"))
    for key, op in ((SH.minInclusive, ">="), (SH.maxInclusive, "<="), (SH.minExclusive, ">"),
                    (SH.maxExclusive, "<")):
        for bound in g.objects(prop, key):
            out.append((f"?this {p} ?v FILTER (!COALESCE(?v {op} {_term(bound)}, false)) }}",
                        f"a value of {p} is not {op} {bound}"))
    for other in g.objects(prop, SH.lessThanOrEquals):
        out.append((f"?this {p} ?v . ?this {_term(other)} ?w FILTER (!COALESCE(?v <= ?w, false)) }}",
                    f"a value of {p} exceeds {_term(other)}"))
    for v in g.objects(prop, SH.hasValue):
        out.append((f"FILTER NOT EXISTS {{ ?this {p} {_term(v)} }} }}", f"{p} does not have the value {_term(v)}"))
    return out


def _conforms(g: Graph, alternative) -> str:
    """A SPARQL expression, true when ``?this`` conforms to one sh:or alternative (a counting property shape)."""
    path = g.value(alternative, SH.path)
    keys = set(g.predicates(alternative)) - {SH.path}
    if path is None or not keys <= {SH.maxCount, SH.minCount, SH.hasValue}:
        raise ShapeError("sh:or alternatives must be property shapes with sh:maxCount 0, sh:minCount 1 or "
                         "sh:hasValue")
    p = _term(path)
    tests = []
    for n in g.objects(alternative, SH.maxCount):
        if int(n) != 0:
            raise ShapeError("sh:or alternatives take sh:maxCount 0 only")
        tests.append(f"NOT EXISTS {{ ?this {p} ?v }}")
    for n in g.objects(alternative, SH.minCount):
        if int(n) != 1:
            raise ShapeError("sh:or alternatives take sh:minCount 1 only")
        tests.append(f"EXISTS {{ ?this {p} ?v }}")
    for v in g.objects(alternative, SH.hasValue):
        tests.append(f"EXISTS {{ ?this {p} {_term(v)} }}")
    return "(" + " && ".join(tests) + ")"


def compile_shapes(shapes: Graph | None = None) -> list[Check]:
    """One SELECT per constraint of every node shape.

    Parameters
    ----------
    shapes : rdflib.Graph, optional
        ``rules/shapes.ttl`` when None.

    Returns
    -------
    checks : list of Check

    Raises
    ------
    ShapeError
        A shape with a target or a constraint component the compiler does not know.

    Examples
    --------
    >>> checks = compile_shapes()
    >>> len(checks) > 30, all("?this" in c.query for c in checks)
    (True, True)
    """
    g = shapes if shapes is not None else Graph().parse(shapes_path(), format="turtle")
    checks = []
    for shape in sorted(set(g.subjects(RDF.type, SH.NodeShape))):
        if (shape, SH.declare, None) not in g:
            checks += _compile_shape(g, shape)
    return checks


def _compile_shape(g: Graph, shape) -> list[Check]:
    unknown = set(g.predicates(shape)) - _NODE_KEYS
    if unknown:
        raise ShapeError(f"shape <{shape}> uses {', '.join(sorted(map(str, unknown)))}: not compiled")
    focus = _focus(g, shape)
    node_message = g.value(shape, SH.message)
    checks = []

    def add(body: str, default: str, path: str | None = None, message: Literal | None = None) -> None:
        # a node shape's message is for its own constraints; a property shape has its own
        text = str(message or (node_message if path is None else None) or default)
        checks.append(Check(str(shape), path, text, f"SELECT DISTINCT ?this WHERE {{\n  {focus}\n  {body}"))

    for prop in g.objects(shape, SH.property):
        path = g.value(prop, SH.path)
        if not isinstance(path, URIRef):
            raise ShapeError(f"shape <{shape}>: only IRI paths are compiled, not {path}")
        for body, default in _property_checks(g, prop, _term(path)):
            add(body, default, str(path), g.value(prop, SH.message))
    for c in g.objects(shape, SH["class"]):
        add(f"FILTER NOT EXISTS {{ ?this {_TYPE} {_term(c)} }} }}", f"not a {c}")
    for negated in g.objects(shape, SH["not"]):
        classes = list(g.objects(negated, SH["class"]))
        if set(g.predicates(negated)) != {SH["class"]} or len(classes) != 1:
            raise ShapeError(f"shape <{shape}>: sh:not takes one sh:class only")
        add(f"FILTER EXISTS {{ ?this {_TYPE} {_term(classes[0])} }} }}", f"a {classes[0]}")
    for alternatives in g.objects(shape, SH["or"]):
        tests = " || ".join(_conforms(g, a) for a in Collection(g, alternatives))
        add(f"FILTER (!({tests})) }}", "conforms to none of the sh:or alternatives")
    for constraint in g.objects(shape, SH.sparql):
        select = _SELECT.match(str(g.value(constraint, SH.select)))
        if select is None:
            raise ShapeError(f"shape <{shape}>: a SPARQL constraint must be SELECT $this WHERE {{ ... }}")
        body = _THIS.sub("?this", select.group(1))
        checks.append(Check(str(shape), None, str(g.value(constraint, SH.message) or node_message or "SPARQL"),
                            prefix_lines(g, constraint) + f"\nSELECT DISTINCT ?this WHERE {{\n  {focus}\n  {body} }}"))
    return checks


@functools.lru_cache(maxsize=2)
def _installed_checks(mtime_ns: int) -> list[Check]:
    """The installed shapes, compiled once per modification time (each ``GET /validate`` asks again)."""
    return compile_shapes()


def validate_store(store: ox.Store, checks: list[Check] | None = None) -> list[Violation]:
    """SHACL violations of the data in ``store``: every graph but the rules' provenance records.

    Parameters
    ----------
    store : pyoxigraph.Store
        The knowledge base's store, with the ontology graph.
    checks : list of Check, optional
        :func:`compile_shapes` when None.

    Returns
    -------
    violations : list of Violation
        Sorted by focus node and path, one per focus node, path and message.

    Examples
    --------
    >>> from sss_kb.store import KnowledgeBase
    >>> kb = KnowledgeBase()
    >>> _ = kb.ensure_ontology()
    >>> kb.update('PREFIX sss: <https://w3id.org/sss/ontology#> '
    ...           'INSERT DATA { <urn:school> a sss:SchoolBuilding ; sss:isChecked true }')
    >>> [v.message for v in validate_store(kb.store)]
    ['a checked building has a check time (sss:checkedAt)']
    """
    checks = _installed_checks(shapes_path().stat().st_mtime_ns) if checks is None else checks
    graphs = [g for g in store.named_graphs()
              if g.value != INFERRED_PROVENANCE_GRAPH and not g.value.startswith(STAGING_GRAPH_BASE)]
    if isinstance(store, ox.Store):
        graphs.append(ox.DefaultGraph())
    elif bool(store.query("ASK { ?s ?p ?o }")):
        # the SPARQL protocol cannot name a remote store's default graph beside named ones: check a copy
        copy = ox.Store()
        copy.load(store.dump(format=ox.RdfFormat.N_QUADS), format=ox.RdfFormat.N_QUADS)
        return validate_store(copy, checks)
    found = set()
    for check in checks:
        for row in store.query(check.query, default_graph=graphs):
            focus = row["this"]
            found.add(Violation(focus.value if isinstance(focus, ox.NamedNode) else str(focus), check.path,
                                check.message))
    return sorted(found, key=lambda v: (v.focus, v.path or "", v.message))


__all__ = ["Check", "ShapeError", "compile_shapes", "validate_store"]

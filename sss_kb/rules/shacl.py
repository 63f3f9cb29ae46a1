"""SHACL integrity shapes (``rules/shapes.ttl``), checked with pySHACL."""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from rdflib import Graph, URIRef
from rdflib.namespace import OWL, RDF, RDFS, SH


def shapes_path() -> Path:
    """The installed ``rules/shapes.ttl``.

    Returns
    -------
    path : Path
        The Turtle file of the SSS integrity shapes.

    Examples
    --------
    >>> path = shapes_path()
    >>> path.name, path.is_file()
    ('shapes.ttl', True)
    """
    return Path(str(resources.files("sss_kb.rule_files"))) / "shapes.ttl"


@dataclass(frozen=True)
class Violation:
    """A SHACL violation: the focus node, the property path (if any) and the shape's message."""

    focus: str
    path: str | None
    message: str

    def __str__(self) -> str:
        return f"{self.focus}{' ' + self.path if self.path else ''}: {self.message}"


def with_class_closure(data: Graph, ontology: Graph) -> Graph:
    """A copy of ``data`` with every individual typed by all the superclasses of its classes.

    It is the part of RDFS inference the shapes need (a school is a building), without running pySHACL's
    own. The ontology's individuals (damage levels, triage categories) come along with their classes.

    Parameters
    ----------
    data : rdflib.Graph
    ontology : rdflib.Graph

    Returns
    -------
    graph : rdflib.Graph

    Examples
    --------
    >>> from sss_kb.vocab import SSS
    >>> onto = Graph().parse(format="turtle", data="@prefix sss: <https://w3id.org/sss/ontology#> . "
    ...     "@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> . "
    ...     "sss:SchoolBuilding rdfs:subClassOf sss:PublicUseBuilding . "
    ...     "sss:PublicUseBuilding rdfs:subClassOf sss:Building .")
    >>> data = Graph().parse(format="turtle", data="<urn:s> a <https://w3id.org/sss/ontology#SchoolBuilding> .")
    >>> sorted(str(c).split("#")[1] for c in with_class_closure(data, onto).objects(None, RDF.type))
    ['Building', 'PublicUseBuilding', 'SchoolBuilding']
    """
    parents: dict = {}
    for c, d in ontology.subject_objects(RDFS.subClassOf):
        if isinstance(d, URIRef):
            parents.setdefault(c, set()).add(d)
    closure: dict = {}

    def supers(c) -> set:
        if c not in closure:
            closure[c] = set()   # guards a cycle of subclasses
            found = set()
            for d in parents.get(c, ()):
                found |= {d} | supers(d)
            closure[c] = found
        return closure[c]

    out = Graph()
    for triple in data:
        out.add(triple)
    for graph in (data, ontology):
        for s, c in list(graph.subject_objects(RDF.type)):
            if graph is ontology and c in (OWL.Class, OWL.ObjectProperty, OWL.DatatypeProperty):
                continue
            if graph is ontology and (c, RDF.type, OWL.Class) not in ontology:
                continue
            out.add((s, RDF.type, c))
            for d in supers(c):
                out.add((s, RDF.type, d))
    return out


def validate(data: Graph, ontology: Graph | None = None) -> list[Violation]:
    """SHACL violations of ``data`` against the SSS shapes; empty when it conforms.

    Every individual is typed by the superclasses of its classes first (:func:`with_class_closure`),
    so a shape on ``sss:Building`` also reaches schools and hospitals.

    Parameters
    ----------
    data : rdflib.Graph
        The instance data.
    ontology : rdflib.Graph, optional
        The ontology; the merged SSS ontology when None.

    Returns
    -------
    violations : list of Violation
        Sorted by focus node and path.

    Examples
    --------
    >>> from rdflib import Namespace
    >>> from sss_kb.vocab import SSS
    >>> data = Graph().parse(format="turtle", data='''
    ... @prefix sss: <https://w3id.org/sss/ontology#> .
    ... @prefix data: <https://w3id.org/sss/data/> .
    ... data:cell1 a sss:SpaceCell ; sss:hasSpaceStatus sss:Free .
    ... data:cell2 a sss:SpaceCell .
    ... data:box1 a sss:BoundingBox ; sss:minX 5e0 ; sss:minY 0e0 ; sss:minZ 0e0 ;
    ...     sss:maxX 1e0 ; sss:maxY 1e0 ; sss:maxZ 1e0 .
    ... ''')
    >>> for violation in validate(data, ontology=Graph()):   # no subclasses to infer here
    ...     print(violation)
    https://w3id.org/sss/data/box1 https://w3id.org/sss/ontology#minX: minX must not exceed maxX
    https://w3id.org/sss/data/cell2 https://w3id.org/sss/ontology#hasSpaceStatus: a space cell has exactly one
    status: free, dangerous, attention needed or unknown
    >>> item = Namespace("https://w3id.org/sss/data/")
    >>> _ = data.add((item.cell2, SSS.hasSpaceStatus, SSS.Unknown))
    >>> _ = data.remove((item.box1, None, None))
    >>> validate(data, ontology=Graph())
    []
    """
    import pyshacl

    if ontology is None:
        from ..ontology import merged_graph

        ontology = merged_graph()
    shapes = Graph().parse(shapes_path(), format="turtle")
    conforms, report, _ = pyshacl.validate(with_class_closure(data, ontology), shacl_graph=shapes,
                                           inference=None, allow_warnings=True)
    if conforms:
        return []
    out = []
    for r in report.subjects(SH.resultSeverity, SH.Violation):
        path = report.value(r, SH.resultPath)
        out.append(Violation(str(report.value(r, SH.focusNode)), str(path) if path is not None else None,
                             str(report.value(r, SH.resultMessage))))
    return sorted(out, key=lambda v: (v.focus, v.path or ""))

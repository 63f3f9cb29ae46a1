"""SHACL integrity shapes (``rules/shapes.ttl``), checked with pySHACL."""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from rdflib import Graph
from rdflib.namespace import SH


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


@dataclass
class Violation:
    """A SHACL violation: the focus node, the property path (if any) and the shape's message."""

    focus: str
    path: str | None
    message: str

    def __str__(self) -> str:
        return f"{self.focus}{' ' + self.path if self.path else ''}: {self.message}"


def validate(data: Graph, ontology: Graph | None = None) -> list[Violation]:
    """SHACL violations of ``data`` against the SSS shapes; empty when it conforms.

    The ontology is used for RDFS inference, so a shape on ``sss:Building``
    also reaches schools and hospitals.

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
    conforms, report, _ = pyshacl.validate(data, shacl_graph=shapes, ont_graph=ontology, inference="rdfs",
                                           allow_warnings=True)
    if conforms:
        return []
    out = []
    for r in report.subjects(SH.resultSeverity, SH.Violation):
        path = report.value(r, SH.resultPath)
        out.append(Violation(str(report.value(r, SH.focusNode)), str(path) if path is not None else None,
                             str(report.value(r, SH.resultMessage))))
    return sorted(out, key=lambda v: (v.focus, v.path or ""))

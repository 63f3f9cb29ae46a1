"""SHACL integrity shapes (``rules/shapes.ttl``), checked with pySHACL."""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from rdflib import Graph
from rdflib.namespace import SH


def shapes_path() -> Path:
    """The installed ``rules/shapes.ttl``."""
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

"""The PROV-O record of an ingest: what was loaded, from where, when, by which robot and scanner."""

from __future__ import annotations

import datetime as _dt

import pyoxigraph as ox

from ..vocab import PROV, SSS
from .errors import KnowledgeBaseError

_XSD = "http://www.w3.org/2001/XMLSchema#"
_RDF_TYPE = ox.NamedNode("http://www.w3.org/1999/02/22-rdf-syntax-ns#type")


def now() -> str:
    """The current UTC time as xsd:dateTime text, to the second."""
    return _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat()


def _literal_dt(value: str) -> ox.Literal:
    return ox.Literal(value, datatype=ox.NamedNode(_XSD + "dateTime"))


def provenance_quads(graph: str, source: str, *, started: str, robot: str | None = None,
                     scanner: str | None = None, triples: int | None = None) -> list[ox.Quad]:
    """The PROV-O record of one ingest, stored inside the ingest's own graph.

    Parameters
    ----------
    graph : str
        The ingest graph; it is the ``prov:Entity`` the record describes.
    source : str
        IRI of what the data came from.
    started : str
        When the ingest began (xsd:dateTime); it ends now.
    robot, scanner : str, optional
        IRIs of the robot and the scanner the data came from.
    triples : int, optional
        The ingest's size, recorded as ``sss:tripleCount``.

    Returns
    -------
    quads : list of pyoxigraph.Quad

    Examples
    --------
    >>> graph = "https://w3id.org/sss/graph/ingest/1"
    >>> quads = provenance_quads(graph, "https://w3id.org/sss/data/scan1", started=now(),
    ...                          robot="https://w3id.org/sss/data/robot1", triples=2)
    >>> len(quads), {q.graph_name.value for q in quads} == {graph}
    (12, True)
    >>> sorted(q.predicate.value.split("#")[-1] for q in quads if q.subject.value == graph + "#ingest")
    ['endedAtTime', 'startedAtTime', 'type', 'used', 'wasAssociatedWith']
    """
    g = gnode = _iri(graph, "graph")
    activity = ox.NamedNode(graph + "#ingest")
    src = _iri(source, "source")
    agents = [_iri(agent, name) for agent, name in ((robot, "robot"), (scanner, "scanner")) if agent]
    ended = now()
    quads = [
        ox.Quad(gnode, _RDF_TYPE, ox.NamedNode(PROV.Entity), g),
        ox.Quad(gnode, ox.NamedNode(PROV.wasGeneratedBy), activity, g),
        ox.Quad(gnode, ox.NamedNode(PROV.wasDerivedFrom), src, g),
        ox.Quad(gnode, ox.NamedNode(PROV.generatedAtTime), _literal_dt(ended), g),
        ox.Quad(activity, _RDF_TYPE, ox.NamedNode(SSS.Ingest), g),
        ox.Quad(activity, ox.NamedNode(PROV.used), src, g),
        ox.Quad(activity, ox.NamedNode(PROV.startedAtTime), _literal_dt(started), g),
        ox.Quad(activity, ox.NamedNode(PROV.endedAtTime), _literal_dt(ended), g),
        ox.Quad(src, _RDF_TYPE, ox.NamedNode(PROV.Entity), g),
    ]
    if triples is not None:
        quads.append(ox.Quad(gnode, ox.NamedNode(SSS.tripleCount),
                             ox.Literal(str(triples), datatype=ox.NamedNode(_XSD + "nonNegativeInteger")), g))
    for agent in agents:
        quads.append(ox.Quad(activity, ox.NamedNode(PROV.wasAssociatedWith), agent, g))
    if robot:
        quads.append(ox.Quad(src, ox.NamedNode(PROV.wasAttributedTo), agents[0], g))
    return quads


def _iri(value: str, what: str) -> ox.NamedNode:
    try:
        return ox.NamedNode(value)
    except ValueError as exc:
        raise KnowledgeBaseError(f"the {what} must be an absolute IRI, not {value!r}: {exc}") from None

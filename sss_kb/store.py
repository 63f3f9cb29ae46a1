"""The knowledge base: an Oxigraph store with one named graph per ingest.

Graphs
------
- ``https://w3id.org/sss/graph/ontology``: the merged SSS ontology;
- ``https://w3id.org/sss/graph/ingest/<id>``: one per ingest, holding the
  ingested facts and their PROV-O record (source, time, robot, scanner);
- ``https://w3id.org/sss/graph/inferred``: facts that rules and reasoners add.

Every query runs on Oxigraph's SPARQL engine with the default graph as the
union of all graphs, so a command post need not know the graph names.
An ingest is one Oxigraph transaction: it commits entirely or not at all.
"""

from __future__ import annotations

import datetime as _dt
import os
import uuid
from dataclasses import dataclass
from pathlib import Path

import pyoxigraph as ox

from . import formats
from .formats import RdfFormat
from .vocab import INFERRED_GRAPH, INGEST_GRAPH_BASE, ONTOLOGY_GRAPH, PROV, SSS, VERSION_IRI

DEFAULT_DATA_DIR = "./sss-data"

_XSD = "http://www.w3.org/2001/XMLSchema#"
_RDF_TYPE = ox.NamedNode("http://www.w3.org/1999/02/22-rdf-syntax-ns#type")
_OWL_VERSION_IRI = ox.NamedNode("http://www.w3.org/2002/07/owl#versionIRI")


class KnowledgeBaseError(ValueError):
    """A request the knowledge base refuses; the message says why."""


class LoadError(KnowledgeBaseError):
    """A file that cannot be loaded; nothing of it was added."""


class QueryError(KnowledgeBaseError):
    """A SPARQL query or update that does not parse or cannot run."""


def data_dir_from_env(explicit: str | os.PathLike | None = None) -> Path:
    """``--data DIR``, else ``$SSS_DATA``, else ``./sss-data``."""
    return Path(explicit or os.environ.get("SSS_DATA") or DEFAULT_DATA_DIR)


def rdf_format_for(path: str | os.PathLike, fmt: str | None = None) -> RdfFormat:
    """The RDF format named by ``fmt``, or else guessed from the file name's suffix.

    Parameters
    ----------
    path : str or path-like
        The file; only its suffix is read.
    fmt : str, optional
        A format name or alias of :mod:`sss_kb.formats` (``ttl``, ``owl``, ``jsonld``...).

    Returns
    -------
    fmt : sss_kb.formats.RdfFormat

    Raises
    ------
    LoadError
        When the name is unknown or the suffix names no format.

    Examples
    --------
    >>> rdf_format_for("scene.ttl").name
    'ttl'
    >>> rdf_format_for("scene.txt", "RDF").name
    'owl'
    """
    if fmt:
        try:
            return formats.rdf_format(fmt)
        except formats.UnknownFormatError as exc:
            raise LoadError(str(exc)) from None
    suffix = Path(path).suffix
    found = formats.rdf_format_for_suffix(suffix)
    if found is None:
        raise LoadError(f"{path}: cannot tell the RDF format from the extension {suffix.lower().lstrip('.')!r}; "
                        f"name it with --format ({', '.join(formats.rdf_names())})")
    return found


@dataclass
class IngestResult:
    """Where an ingest went and how many triples it added (its PROV-O record not counted)."""

    graph: str
    triples: int
    source: str


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat()


def _literal_dt(value: str) -> ox.Literal:
    return ox.Literal(value, datatype=ox.NamedNode(_XSD + "dateTime"))


class KnowledgeBase:
    """An SSS knowledge base over an Oxigraph store.

    ``KnowledgeBase(path)`` persists in the directory ``path``;
    ``KnowledgeBase()`` is in memory (tests).
    """

    def __init__(self, path: str | os.PathLike | None = None):
        self.path = Path(path) if path is not None else None
        if self.path is not None:
            if self.path.exists() and not self.path.is_dir():
                raise KnowledgeBaseError(f"{self.path} is a file, not a knowledge base directory")
            self.path.mkdir(parents=True, exist_ok=True)
            try:
                self.store = ox.Store(str(self.path))
            except OSError as exc:
                if "lock" in str(exc).lower():
                    raise KnowledgeBaseError(f"the knowledge base in {self.path} is open in another process "
                                             "(is `sss serve` running on it?); stop it or use another --data") from None
                raise KnowledgeBaseError(f"cannot open the knowledge base in {self.path}: {exc}") from None
        else:
            self.store = ox.Store()

    # -- life cycle ---------------------------------------------------------
    def close(self) -> None:
        if self.path is not None:
            self.store.flush()
        del self.store

    def __enter__(self) -> KnowledgeBase:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- ontology -----------------------------------------------------------
    def ontology_version(self) -> str | None:
        """The owl:versionIRI of the ontology stored in the ontology graph, if any."""
        g = ox.NamedNode(ONTOLOGY_GRAPH)
        for q in self.store.quads_for_pattern(None, _OWL_VERSION_IRI, None, g):
            if q.subject.value == "https://w3id.org/sss/ontology":
                return q.object.value
        return None

    def ensure_ontology(self, *, force: bool = False) -> bool:
        """Put the current SSS ontology in its graph; True when it was (re)loaded.

        Replacing the previous version and loading the new one is one update,
        so a reader never sees a knowledge base without its ontology.
        """
        if not force and self.ontology_version() == VERSION_IRI:
            return False
        from .ontology import merged_graph

        nt = merged_graph().serialize(format="nt", encoding="utf-8").decode("utf-8")
        self.store.update(f"DROP SILENT GRAPH <{ONTOLOGY_GRAPH}> ;\n"
                          f"INSERT DATA {{ GRAPH <{ONTOLOGY_GRAPH}> {{\n{nt}\n}} }}")
        return True

    # -- loading ------------------------------------------------------------
    def parse_file(self, path: str | os.PathLike, fmt: str | None = None,
                   graph: str | None = None) -> list[ox.Quad]:
        """Parse a whole RDF file in memory; a syntax error names the file and line."""
        path = Path(path)
        if not path.is_file():
            raise LoadError(f"{path}: no such file")
        syntax = rdf_format_for(path, fmt)
        rdf_format = syntax.oxigraph
        target = ox.NamedNode(graph) if graph else ox.DefaultGraph()
        if rdf_format == ox.RdfFormat.RDF_XML:
            _check_well_formed_xml(path)
        try:
            with path.open("rb") as f:
                quads = [q if syntax.quads else ox.Quad(q.subject, q.predicate, q.object, target)
                         for q in ox.parse(f, format=rdf_format, base_iri=path.resolve().as_uri())]
        except SyntaxError as exc:
            line = getattr(exc, "lineno", None)
            where = f"{path}:{line}" if line else str(path)
            msg = exc.msg if hasattr(exc, "msg") else exc
            raise LoadError(f"{where}: syntax error: {msg}; nothing was loaded") from exc
        except (ValueError, UnicodeDecodeError) as exc:
            raise LoadError(f"{path}: cannot parse as {rdf_format.name}: {exc}; nothing was loaded") from exc
        return quads

    def new_ingest_graph(self) -> str:
        return INGEST_GRAPH_BASE + uuid.uuid4().hex

    def provenance_quads(self, graph: str, source: str, *, started: str, robot: str | None = None,
                         scanner: str | None = None, triples: int | None = None) -> list[ox.Quad]:
        """The PROV-O record of one ingest, stored inside the ingest's own graph."""
        g = gnode = ox.NamedNode(graph)
        activity = ox.NamedNode(graph + "#ingest")
        src = ox.NamedNode(source)
        ended = _now()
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
        for agent in (robot, scanner):
            if agent:
                quads.append(ox.Quad(activity, ox.NamedNode(PROV.wasAssociatedWith), ox.NamedNode(agent), g))
        if robot:
            quads.append(ox.Quad(src, ox.NamedNode(PROV.wasAttributedTo), ox.NamedNode(robot), g))
        return quads

    def load_file(self, path: str | os.PathLike, *, graph: str | None = None, fmt: str | None = None,
                  robot: str | None = None, scanner: str | None = None, replace: bool = False,
                  source: str | None = None) -> IngestResult:
        """Load an RDF file as one ingest, in one transaction.

        ``source`` names where the data came from (default: the file's URI).

        The file is parsed whole before anything is written; a file with an
        error is refused with its line number and the store is unchanged.
        """
        started = _now()
        path = Path(path)
        graph = graph or self.new_ingest_graph()
        self._check_target_graph(graph, replace)
        quads = self.parse_file(path, fmt, graph)
        if any(not isinstance(q.graph_name, ox.DefaultGraph) and q.graph_name.value != graph for q in quads):
            raise LoadError(f"{path}: holds named graphs of its own; load it with `sss kb load` into one graph "
                            "per file, or split it")
        source = source or path.resolve().as_uri()
        n = len(quads)
        quads += self.provenance_quads(graph, source, started=started, robot=robot, scanner=scanner, triples=n)
        self._commit(graph, quads, replace)
        return IngestResult(graph=graph, triples=n, source=source)

    def ingest_quads(self, quads: list[ox.Quad], *, source: str, graph: str | None = None,
                     robot: str | None = None, scanner: str | None = None, replace: bool = False) -> IngestResult:
        """Add already-built quads (default graph ones go to the ingest graph) as one ingest."""
        started = _now()
        graph = graph or self.new_ingest_graph()
        self._check_target_graph(graph, replace)
        g = ox.NamedNode(graph)
        quads = [ox.Quad(q.subject, q.predicate, q.object, g) for q in quads]
        n = len(quads)
        quads += self.provenance_quads(graph, source, started=started, robot=robot, scanner=scanner, triples=n)
        self._commit(graph, quads, replace)
        return IngestResult(graph=graph, triples=n, source=source)

    def _check_target_graph(self, graph: str, replace: bool) -> None:
        if graph in (ONTOLOGY_GRAPH, INFERRED_GRAPH):
            what = "ontology" if graph == ONTOLOGY_GRAPH else "inferred facts"
            raise KnowledgeBaseError(f"<{graph}> is reserved for the {what}")
        try:
            ox.NamedNode(graph)
        except ValueError as exc:
            raise KnowledgeBaseError(f"graph name {graph!r} is not an absolute IRI: {exc}") from None
        if not replace and self.graph_size(graph) > 0:
            raise KnowledgeBaseError(f"graph <{graph}> already holds data; pass replace=True (--replace) to replace it")

    def _commit(self, graph: str, quads: list[ox.Quad], replace: bool) -> None:
        if replace and self.graph_size(graph) > 0:
            body = "\n".join(f"{q.subject} {q.predicate} {q.object} ." for q in quads)
            self.store.update(f"DROP SILENT GRAPH <{graph}> ;\nINSERT DATA {{ GRAPH <{graph}> {{\n{body}\n}} }}")
        else:
            self.store.extend(quads)  # atomic in Oxigraph

    # -- reading ------------------------------------------------------------
    def graph_size(self, graph: str) -> int:
        return sum(1 for _ in self.store.quads_for_pattern(None, None, None, ox.NamedNode(graph)))

    def graphs(self) -> list[str]:
        return sorted(g.value for g in self.store.named_graphs())

    def ingests(self) -> list[dict]:
        """Each ingest graph with its source, time, robot and size."""
        q = f"""
        PREFIX prov: <{PROV}>
        PREFIX sss: <{SSS}>
        SELECT ?g ?source ?time ?robot ?n WHERE {{
          GRAPH ?g {{ ?g prov:wasDerivedFrom ?source ; prov:generatedAtTime ?time .
                     OPTIONAL {{ ?g sss:tripleCount ?n }}
                     OPTIONAL {{ ?source prov:wasAttributedTo ?robot }} }}
          FILTER(STRSTARTS(STR(?g), "{INGEST_GRAPH_BASE}"))
        }} ORDER BY ?time"""
        out = []
        for row in self.store.query(q):
            out.append({k: (row[k].value if row[k] is not None else None)
                        for k in ("g", "source", "time", "robot", "n")})
        return out

    def __len__(self) -> int:
        return len(self.store)

    def query(self, sparql: str, *, union: bool = True):
        """Run a SPARQL 1.1 query on Oxigraph; bad SPARQL raises QueryError naming the problem."""
        try:
            return self.store.query(sparql, use_default_graph_as_union=union)
        except SyntaxError as exc:
            raise QueryError(f"SPARQL syntax error: {exc}") from None
        except (OSError, RuntimeError, ValueError) as exc:
            raise QueryError(f"SPARQL query failed: {exc}") from None

    def update(self, sparql: str) -> None:
        """Run a SPARQL 1.1 Update as one transaction."""
        try:
            self.store.update(sparql)
        except SyntaxError as exc:
            raise QueryError(f"SPARQL Update syntax error: {exc}") from None
        except (OSError, RuntimeError, ValueError) as exc:
            raise QueryError(f"SPARQL Update failed: {exc}") from None

    def export(self, fmt: str = "ttl", *, graph: str | None = None, include_ontology: bool = True) -> bytes:
        """Serialise the knowledge base (or one graph) as ttl, owl (RDF/XML), jsonld, nt, nq or trig (sss_kb.formats).

        Triple formats merge the chosen graphs into one graph.
        """
        syntax = rdf_format_for("", fmt)
        graphs = [graph] if graph else [g for g in self.graphs() if include_ontology or g != ONTOLOGY_GRAPH]
        quads = [q for g in graphs for q in self.store.quads_for_pattern(None, None, None, ox.NamedNode(g))]
        kwargs = {"prefixes": _prefixes()} if syntax.prefixes else {}
        if syntax.quads:
            return ox.serialize(quads, format=syntax.oxigraph, **kwargs) or b""
        if not graph:
            quads += self.store.quads_for_pattern(None, None, None, ox.DefaultGraph())
        triples = list(dict.fromkeys(q.triple for q in quads))  # merged, first occurrence kept
        return ox.serialize(triples, format=syntax.oxigraph, **kwargs) or b""

    def data_graph(self, *, include_inferred: bool = False):
        """The asserted instance data (every ingest graph, plus the default graph) as an rdflib Graph."""
        import rdflib

        g = rdflib.Graph()
        names = [n for n in self.graphs() if n != ONTOLOGY_GRAPH and (include_inferred or n != INFERRED_GRAPH)]
        quads = [q for n in names for q in self.store.quads_for_pattern(None, None, None, ox.NamedNode(n))]
        quads += list(self.store.quads_for_pattern(None, None, None, ox.DefaultGraph()))
        if quads:
            g.parse(data=ox.serialize([q.triple for q in quads], format=ox.RdfFormat.N_TRIPLES), format="nt")
        return g


def _check_well_formed_xml(path: Path) -> None:
    """Oxigraph's RDF/XML parser accepts a truncated document silently; expat does not."""
    import xml.parsers.expat

    parser = xml.parsers.expat.ParserCreate()
    try:
        with path.open("rb") as f:
            parser.ParseFile(f)
    except xml.parsers.expat.ExpatError as exc:
        raise LoadError(f"{path}:{exc.lineno}: malformed XML: {xml.parsers.expat.errors.messages[exc.code]}; "
                        "nothing was loaded") from None


def _prefixes() -> dict[str, str]:
    from .vocab import PREFIXES

    return dict(PREFIXES)

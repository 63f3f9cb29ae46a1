"""The knowledge base: an Oxigraph store in a directory or in memory, or a remote SPARQL store; one named
graph per ingest.

The two back ends are behind one interface, the part of ``pyoxigraph.Store`` this module calls
(:mod:`sss_kb.store.remote` lists it): an embedded ``pyoxigraph.Store``, or a
:class:`~sss_kb.store.remote.RemoteStore` that speaks the SPARQL 1.1 and Graph Store protocols to an
Oxigraph server or another SPARQL store. Every write is one request to either, and so one transaction.
"""

from __future__ import annotations

import os
import tempfile
import uuid
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import pyoxigraph as ox

from ..formats import rdf_format
from ..vocab import (
    INFERRED_GRAPH,
    INFERRED_PROVENANCE_GRAPH,
    INGEST_GRAPH_BASE,
    ONTOLOGY_GRAPH,
    ONTOLOGY_IRI,
    PROV,
    SITE_GRAPH,
    SSS,
    STAGING_GRAPH_BASE,
    VERSION_IRI,
)
from .errors import KnowledgeBaseError, LoadError, QueryError
from .provenance import now, provenance_quads
from .rdf_files import parse_rdf_data, parse_rdf_file, rdf_format_for
from .remote import RemoteStore
from .sparql_text import SparqlTextError, named_graph_iris, names_dataset, operations, rewrite_where, with_dataset

_OWL_VERSION_IRI = ox.NamedNode("http://www.w3.org/2002/07/owl#versionIRI")
_OWL_IMPORTS = ox.NamedNode("http://www.w3.org/2002/07/owl#imports")
# which staged graph replaces which graph, written in the transaction that commits an ingest
_STAGED = ox.NamedNode(STAGING_GRAPH_BASE + "manifest")
_REPLACES = ox.NamedNode(STAGING_GRAPH_BASE + "replaces")
_DEFAULT_TARGET = STAGING_GRAPH_BASE + "default-graph"   # what the manifest names the default graph


@dataclass
class IngestResult:
    """Where an ingest went and how many triples it added (its PROV-O record not counted)."""

    graph: str
    triples: int
    source: str


class KnowledgeBase:
    """An SSS knowledge base over an Oxigraph store.

    Parameters
    ----------
    path : str or path-like, optional
        The directory the store persists in (created when missing); in memory when None.
    store : str or RemoteStore, optional
        A remote SPARQL store (its URL: ``http://host:7878`` for ``oxigraph serve``) to keep the knowledge
        base in, in place of a directory.

    Examples
    --------
    >>> kb = KnowledgeBase()
    >>> kb.update('PREFIX sss: <https://w3id.org/sss/ontology#> '
    ...           'INSERT DATA { GRAPH <https://example.org/g> { <https://example.org/b1> sss:isChecked true } }')
    >>> [row["b"].value for row in kb.query("SELECT ?b WHERE { ?b ?p true }")]
    ['https://example.org/b1']
    >>> kb.graphs()
    ['https://example.org/g']
    """

    def __init__(self, path: str | os.PathLike | None = None, *, store: str | RemoteStore | None = None):
        self.generation = 0   # writes through this object (see `writing`)
        self.path = Path(path) if path is not None and store is None else None
        if store is not None:
            self.store = store if isinstance(store, RemoteStore) else RemoteStore(store)
            self._publish_staged()   # an ingest whose process died after its commit: finish it
        elif self.path is not None:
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
            self._publish_staged()   # an ingest killed after its commit: finish it
        else:
            self.store = ox.Store()

    @contextmanager
    def writing(self):
        """Around every write to the store, here and in the modules that write to ``store`` themselves (the
        rules): `generation` counts them, once each is done (or has failed, and may have changed something),
        so that what was measured on the data before it is known to be old. Another process writing to a
        remote store is not counted."""
        try:
            yield
        finally:
            self.generation += 1

    @property
    def remote(self) -> bool:
        """Whether the knowledge base is kept in a remote store."""
        return isinstance(self.store, RemoteStore)

    # -- life cycle ---------------------------------------------------------
    def close(self) -> None:
        """Write a persistent store to disk and let go of it (and of the directory's lock)."""
        if self.path is not None:
            self.store.flush()
        if self.remote:
            self.store.close()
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

        Parameters
        ----------
        force : bool, optional
            Reload it even when the stored version is the current one.

        Returns
        -------
        loaded : bool
            False when the current version was already there.

        The new version replaces the previous one in one commit, so a reader never sees a knowledge base
        without its ontology.
        """
        if not force and self.ontology_version() == VERSION_IRI:
            return False
        from ..ontology import merged_graph

        nt = merged_graph().serialize(format="nt", encoding="utf-8").decode("utf-8")
        lines = [line[:-2] for line in nt.splitlines() if line.endswith(" .")]
        # a load and a move rather than one INSERT DATA: a remote store may cap an update's size (Oxigraph's
        # server at 1 MiB), not a load's
        self._commit({ONTOLOGY_GRAPH: lines}, [ONTOLOGY_GRAPH] if self.holds_data(ONTOLOGY_GRAPH) else [])
        return True

    # -- loading ------------------------------------------------------------
    def parse_file(self, path: str | os.PathLike, fmt: str | None = None,
                   graph: str | None = None) -> list[ox.Quad]:
        """Parse a whole RDF file in memory, as :meth:`load_file` does (see :func:`parse_rdf_file`)."""
        return parse_rdf_file(path, fmt, graph)

    def new_ingest_graph(self) -> str:
        """A fresh ingest graph IRI under ``https://w3id.org/sss/graph/ingest/``."""
        return INGEST_GRAPH_BASE + uuid.uuid4().hex

    def load_file(self, path: str | os.PathLike, *, graph: str | None = None, fmt: str | None = None,
                  robot: str | None = None, scanner: str | None = None, replace: bool = False,
                  source: str | None = None) -> IngestResult:
        """Load an RDF file as one ingest, in one transaction.

        Parameters
        ----------
        path : str or path-like
            The RDF file.
        graph : str, optional
            The graph to load into; a new ingest graph when None.
        fmt : str, optional
            The file's format name (:mod:`sss_kb.formats`); guessed from the suffix when None.
        robot, scanner : str, optional
            IRIs of the robot and the scanner the data came from (PROV-O).
        replace : bool, optional
            Replace the graph's content when it already holds data (else that is an error).
        source : str, optional
            IRI of where the data came from; the file's URI when None.

        Returns
        -------
        result : IngestResult

        The file is parsed whole before anything is written; a file with an
        error is refused with its line number and the store is unchanged.
        """
        started = now()
        path = Path(path)
        graph = graph or self.new_ingest_graph()
        self._check_target_graph(graph, replace)
        quads = self.parse_file(path, fmt, graph)
        if any(not isinstance(q.graph_name, ox.DefaultGraph) and q.graph_name.value != graph for q in quads):
            raise LoadError(f"{path}: holds named graphs of its own; load it with `sss kb load` into one graph "
                            "per file, or split it")
        source = source or path.resolve().as_uri()
        g = ox.NamedNode(graph)
        quads = [q if q.graph_name == g else ox.Quad(q.subject, q.predicate, q.object, g) for q in quads]
        n = len(quads)
        quads += provenance_quads(graph, source, started=started, robot=robot, scanner=scanner, triples=n)
        if replace and self.holds_data(graph):
            self._commit({graph: _lines(quads)}, [graph])
        else:
            with self.writing():
                self.store.extend(quads)  # atomic in Oxigraph
        return IngestResult(graph=graph, triples=n, source=source)

    def load_data(self, data: bytes, fmt: str, *, name: str = "request body", graph: str | None = None,
                  robot: str | None = None, scanner: str | None = None, replace: bool = False,
                  source: str | None = None) -> IngestResult:
        """Load an RDF document held in memory (an HTTP upload) as one ingest, as :meth:`load_file` does.

        Parameters
        ----------
        data : bytes
            The document.
        fmt : str
            Its format's name (:mod:`sss_kb.formats`).
        name : str, optional
            What error messages call the document, in place of a file name.
        graph, robot, scanner, replace
            As for :meth:`load_file`.
        source : str, optional
            IRI of where the data came from; a fresh ``urn:sss:upload:`` IRI when None.

        Returns
        -------
        result : IngestResult
        """
        with tempfile.TemporaryDirectory(prefix="sss-ingest-") as tmp:
            path = Path(tmp) / f"upload.{fmt}"
            path.write_bytes(data)
            try:
                return self.load_file(path, graph=graph, fmt=fmt, robot=robot, scanner=scanner, replace=replace,
                                      source=source or f"urn:sss:upload:{uuid.uuid4().hex}")
            except LoadError as exc:
                raise LoadError(str(exc).replace(str(path), name)) from None

    def ingest_quads(self, quads: list[ox.Quad], *, source: str, graph: str | None = None,
                     robot: str | None = None, scanner: str | None = None, replace: bool = False,
                     rewrite: dict[str, list[ox.Quad]] | None = None) -> IngestResult:
        """Add already-built quads as one ingest, in one transaction; each goes to the ingest graph.

        Parameters are those of :meth:`load_file`, with the quads in place of a file, and:

        rewrite : dict, optional
            Graphs derived from every ingest (the site graph) to their new content, replaced in the same
            transaction.

        Examples
        --------
        >>> kb = KnowledgeBase()
        >>> b1 = ox.NamedNode("https://w3id.org/sss/data/b1")
        >>> checked = ox.NamedNode("https://w3id.org/sss/ontology#isChecked")
        >>> r = kb.ingest_quads([ox.Quad(b1, checked, ox.Literal(False))], source="urn:example:scan-1",
        ...                     graph="https://w3id.org/sss/graph/ingest/scan-1")
        >>> r.triples, len(kb.ingests())
        (1, 1)
        """
        return self.ingest_lines(_lines(quads), source=source, graph=graph, robot=robot, scanner=scanner,
                                 replace=replace, rewrite={k: _lines(v) for k, v in (rewrite or {}).items()})

    def ingest_lines(self, lines: list[str], *, source: str, graph: str | None = None,
                     robot: str | None = None, scanner: str | None = None, replace: bool = False,
                     rewrite: dict[str, list[str]] | None = None) -> IngestResult:
        """:meth:`ingest_quads` with triples as N-Triples statements (no final " ."), as the mapping writes them.

        Oxigraph parses the text in the transaction that stores it, which costs less than a Python quad
        per triple. The terms are not checked here: they come from the mapping, which checks the IRIs a
        user gives.

        Examples
        --------
        >>> kb = KnowledgeBase()
        >>> line = '<https://w3id.org/sss/data/b1> <https://w3id.org/sss/ontology#isChecked> "false"^^<' \\
        ...        'http://www.w3.org/2001/XMLSchema#boolean>'
        >>> kb.ingest_lines([line], source="urn:example:scan-1", graph="https://w3id.org/sss/graph/ingest/s1").triples
        1
        """
        started = now()
        graph = graph or self.new_ingest_graph()
        self._check_target_graph(graph, replace)
        n = len(lines)
        by_graph = {graph: lines + _lines(provenance_quads(graph, source, started=started, robot=robot,
                                                           scanner=scanner, triples=n))}
        drop = [graph] if replace and self.holds_data(graph) else []
        for name, derived in (rewrite or {}).items():
            by_graph[name] = derived
            if self.holds_data(name):
                drop.append(name)
        self._commit(by_graph, drop)
        return IngestResult(graph=graph, triples=n, source=source)

    def _check_target_graph(self, graph: str, replace: bool) -> None:
        if graph in (ONTOLOGY_GRAPH, INFERRED_GRAPH, SITE_GRAPH) or graph.startswith(INFERRED_GRAPH + "/"):
            what = {ONTOLOGY_GRAPH: "ontology", SITE_GRAPH: "site's objects, which sss ingest writes"}.get(
                graph, "inferred facts")
            raise KnowledgeBaseError(f"<{graph}> is reserved for the {what}")
        _graph_node(graph)
        if not replace and self.holds_data(graph):
            raise KnowledgeBaseError(f"graph <{graph}> already holds data; pass replace=True (--replace) to replace it")

    def _commit(self, by_graph: dict[str, list[str]], drop: list[str]) -> None:
        """Replace the graphs ``drop`` and add the triples of each graph, as one commit.

        One load is one transaction in Oxigraph, and it takes triples more than twice as fast as the
        INSERT DATA of an update (``bench/ingest.py``); it is lenient, not validating the IRIs again,
        since every term here is already checked. A load cannot drop a graph, so the new content of
        each graph in ``drop`` goes to a staging graph in that same load, with a manifest saying which
        graph it replaces: that load is the commit. One update then moves each staged graph over the
        one it replaces, and so does the next open of the store when the process died in between.
        Queries leave the staging graphs out, except one that names its own dataset (FROM).

        A remote store takes the commit as one SPARQL Update request instead, which the store runs as
        one transaction (SPARQL 1.1 Update, section 2: each request is treated atomically): no staging
        graph is ever written there, so that a query need not first ask the store for one, and so
        that another process's query never meets one.
        """
        if self.remote:
            ops = [f"DROP SILENT GRAPH <{name}>" if name else "CLEAR SILENT DEFAULT" for name in drop]
            quads = [f"GRAPH <{name}> {{\n" + " .\n".join(lines) + " .\n}" if name else " .\n".join(lines) + " ."
                     for name, lines in by_graph.items() if lines]
            if quads:
                ops.append("INSERT DATA {\n" + "\n".join(quads) + "\n}")
            if ops:
                with self.writing():
                    self.store.update(" ;\n".join(ops))
            return
        staged = {name: f"{STAGING_GRAPH_BASE}{uuid.uuid4().hex}" for name in drop}
        blocks = [(staged.get(name, name), lines) for name, lines in by_graph.items() if lines]
        blocks += [(_STAGED.value, [f"<{stage}> {_REPLACES} <{name or _DEFAULT_TARGET}>"
                                    for name, stage in staged.items()])]
        body = "\n".join((f"GRAPH <{name}> {{\n" if name else "{\n") + " .\n".join(lines) + " .\n}"
                         for name, lines in blocks if lines)
        with self.writing():
            self.store.load(body.encode("utf-8"), format=ox.RdfFormat.TRIG, lenient=True)
        if staged:
            self._publish_staged()

    def _publish_staged(self) -> None:
        """Move each staged graph over the graph it replaces, and drop the manifest, in one update."""
        if not self.store.contains_named_graph(_STAGED):
            return
        ops = []
        for q in self.store.quads_for_pattern(None, _REPLACES, None, _STAGED):
            stage, target = q.subject.value, q.object.value
            into = "DEFAULT" if target == _DEFAULT_TARGET else f"<{target}>"
            ops.append(f"DROP SILENT GRAPH {into}" if into != "DEFAULT" else "CLEAR SILENT DEFAULT")
            if self.store.contains_named_graph(ox.NamedNode(stage)):   # none when the graph's new content is empty
                ops.append(f"MOVE <{stage}> TO {into}")
        ops.append(f"DROP GRAPH <{_STAGED.value}>")
        with self.writing():
            self.store.update(" ;\n".join(ops))

    # -- the Graph Store Protocol: one graph at a time, None for the default graph ----------------------
    def has_graph(self, graph: str | None) -> bool:
        """Whether the named graph exists (it may be empty); the default graph always does."""
        return graph is None or self.store.contains_named_graph(_graph_node(graph))

    def graph_document(self, graph: str | None, fmt: str) -> bytes:
        """One graph (the default graph when None) as an RDF document in the triple format ``fmt``."""
        source = ox.DefaultGraph() if graph is None else _graph_node(graph)
        return self.store.dump(format=rdf_format(fmt).oxigraph, from_graph=source) or b""

    def put_graph(self, graph: str | None, data: bytes, fmt: str, *, base_iri: str | None = None) -> bool:
        """Make a graph (the default graph when None) hold exactly the document, in one transaction.

        Returns
        -------
        created : bool
            The named graph did not exist before.

        Raises
        ------
        LoadError
            The document does not parse; nothing was changed.
        KnowledgeBaseError
            The graph is one SSS keeps itself (the ontology, the site, the inferred facts).
        """
        self._check_writable(graph)
        quads = parse_rdf_data(data, fmt, graph=graph, base_iri=base_iri)
        created = not self.has_graph(graph)
        if not quads:
            target = "DEFAULT" if graph is None else f"<{graph}>"
            with self.writing():
                self.store.update("CLEAR SILENT DEFAULT" if graph is None else
                                  f"DROP SILENT GRAPH {target} ;\nCREATE GRAPH {target}")
        else:
            self._commit({graph or "": _lines(quads)}, [] if created else [graph or ""])
        return created

    def post_graph(self, graph: str | None, documents: list[tuple[bytes, str]], *,
                   base_iri: str | None = None) -> bool:
        """Add the triples of the documents (each ``(data, fmt)``) to a graph, in one transaction.

        Returns
        -------
        created : bool
            The named graph did not exist before.
        """
        self._check_writable(graph)
        quads = [q for data, fmt in documents for q in parse_rdf_data(data, fmt, graph=graph, base_iri=base_iri)]
        created = not self.has_graph(graph)
        if quads:
            with self.writing():
                self.store.extend(quads)   # atomic in Oxigraph
        elif created:
            with self.writing():
                self.store.update(f"CREATE GRAPH <{graph}>")
        return created

    def delete_graph(self, graph: str | None) -> bool:
        """Drop a named graph, or empty the default graph (None); False when the named graph did not exist."""
        self._check_writable(graph)
        if not self.has_graph(graph):
            return False
        with self.writing():
            self.store.update("CLEAR DEFAULT" if graph is None else f"DROP GRAPH <{graph}>")
        return True

    def _check_writable(self, graph: str | None) -> None:
        if graph is None:
            return
        if graph in (ONTOLOGY_GRAPH, INFERRED_GRAPH, SITE_GRAPH) or graph.startswith(
                (INFERRED_GRAPH + "/", STAGING_GRAPH_BASE)):
            raise KnowledgeBaseError(f"<{graph}> is a graph SSS keeps itself; write it with sss ontology, "
                                     "sss ingest or sss rules run")
        _graph_node(graph)

    def holds_data(self, graph: str) -> bool:
        """Whether the named graph holds any triple (without counting them all)."""
        return bool(self.store.query(f"ASK {{ GRAPH {_graph_node(graph)} {{ ?s ?p ?o }} }}"))

    def graph_size(self, graph: str) -> int:
        """How many triples the named graph holds."""
        rows = self.store.query(f"SELECT (COUNT(*) AS ?n) {{ GRAPH {_graph_node(graph)} {{ ?s ?p ?o }} }}")
        return int(next(iter(rows))[0].value)

    def graphs(self) -> list[str]:
        """The IRIs of the named graphs, sorted (an ingest's staging graphs left out)."""
        return sorted(g.value for g in self.store.named_graphs() if not g.value.startswith(STAGING_GRAPH_BASE))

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

    def query(self, sparql: str, *, union: bool = True, default_graphs: list[str] | None = None,
              named_graphs: list[str] | None = None, base_iri: str | None = None):
        """Run a SPARQL 1.1 query on Oxigraph; bad SPARQL raises QueryError naming the problem.

        Parameters
        ----------
        sparql : str
            The query.
        union : bool, optional
            Query the union of all graphs as the default graph (else the default graph alone), unless the
            query names its own dataset (FROM, FROM NAMED).
        default_graphs, named_graphs : list of str, optional
            The dataset as the SPARQL Protocol's ``default-graph-uri`` and ``named-graph-uri`` give it: when
            either is given, the two replace the query's own dataset, and a list not given is empty.
        base_iri : str, optional
            The IRI relative IRIs in the query resolve against.

        Returns
        -------
        result : pyoxigraph.QuerySolutions, QueryBoolean or QueryTriples
            Read it in the thread that ran the query.

        Examples
        --------
        >>> kb = KnowledgeBase()
        >>> kb.update("INSERT DATA { GRAPH <urn:a> { <urn:x> <urn:p> 1 } GRAPH <urn:b> { <urn:y> <urn:p> 2 } }")
        >>> [r[0].value for r in kb.query("SELECT ?s FROM <urn:a> WHERE { ?s <urn:p> ?o }")]
        ['urn:x']
        >>> [r[0].value for r in kb.query("SELECT ?s WHERE { ?s <urn:p> ?o }", default_graphs=["urn:b"])]
        ['urn:y']
        """
        try:
            if default_graphs is not None or named_graphs is not None:
                return self.store.query(sparql, default_graph=_nodes(default_graphs, "default-graph-uri"),
                                        named_graphs=_nodes(named_graphs, "named-graph-uri"), base_iri=base_iri)
            if not union or names_dataset(sparql):
                return self.store.query(sparql, base_iri=base_iri)
            # an ingest between its commit and its move: the union without the staging graphs (a remote
            # store never holds one past its opening: see _commit)
            if not self.remote and self.store.contains_named_graph(_STAGED):
                graphs = [ox.NamedNode(g) for g in self.graphs()]
                return self.store.query(sparql, default_graph=[*graphs, ox.DefaultGraph()], named_graphs=graphs,
                                        base_iri=base_iri)
            return self.store.query(sparql, use_default_graph_as_union=True, base_iri=base_iri)
        except KnowledgeBaseError:
            raise   # a remote store that does not answer, a graph name that is not an IRI
        except SyntaxError as exc:
            raise QueryError(f"SPARQL syntax error: {exc}") from None
        except (OSError, RuntimeError, ValueError) as exc:
            raise QueryError(f"SPARQL query failed: {exc}") from None

    def update(self, sparql: str, *, using_graphs: list[str] | None = None,
               using_named_graphs: list[str] | None = None, base_iri: str | None = None) -> None:
        """Run a SPARQL 1.1 Update as one transaction.

        Each WHERE reads the union of the graphs, as a query does, unless its operation names its own
        dataset (USING, USING NAMED, WITH) or the protocol's ``using_graphs`` and ``using_named_graphs``
        give one. What the templates write without GRAPH goes to the default graph.

        Parameters
        ----------
        sparql : str
            The update.
        using_graphs, using_named_graphs : list of str, optional
            The dataset of every WHERE, as the SPARQL Protocol's ``using-graph-uri`` and
            ``using-named-graph-uri`` give it; an update that names its own as well is refused.
        base_iri : str, optional
            The IRI relative IRIs in the update resolve against.

        Examples
        --------
        >>> kb = KnowledgeBase()
        >>> kb.update("INSERT DATA { GRAPH <urn:scan> { <urn:b1> <urn:checked> false } }")
        >>> kb.update("DELETE { GRAPH ?g { ?b <urn:checked> false } } INSERT { GRAPH ?g { ?b <urn:checked> true } } "
        ...           "WHERE { ?b <urn:checked> false GRAPH ?g { ?b <urn:checked> false } }")
        >>> bool(kb.query("ASK { GRAPH <urn:scan> { <urn:b1> <urn:checked> true } }"))
        True
        """
        try:
            if using_graphs is not None or using_named_graphs is not None:
                text = with_dataset(sparql, [n.value for n in _nodes(using_graphs, "using-graph-uri")],
                                    [n.value for n in _nodes(using_named_graphs, "using-named-graph-uri")])
            else:
                text = self._over_union(sparql)
            with self.writing():
                self.store.update(text, base_iri=base_iri)
        except SparqlTextError as exc:
            raise QueryError(f"SPARQL Update refused: {exc}") from None
        except KnowledgeBaseError:
            raise
        except SyntaxError as exc:
            raise QueryError(f"SPARQL Update syntax error: {exc}") from None
        except (OSError, RuntimeError, ValueError) as exc:
            raise QueryError(f"SPARQL Update failed: {exc}") from None

    def _over_union(self, sparql: str) -> str:
        """The update with each WHERE that names no dataset read over the union of the graphs: USING each
        graph, and a copy of the default graph (USING cannot name it) made before the operation and dropped
        at the end, all in the same request."""
        try:
            ops = operations(sparql)
        except SparqlTextError:
            return sparql   # Oxigraph's parser then names the problem
        if not any(op.where is not None and not op.dataset for op in ops):
            return sparql
        graphs = sorted(set(self.graphs()) | named_graph_iris(sparql))
        copy = f"{STAGING_GRAPH_BASE}{uuid.uuid4().hex}/default"
        clause = f"USING <{copy}> " + "".join(f"USING <{g}> " for g in graphs) + "".join(
            f"USING NAMED <{g}> " for g in graphs)
        before = f"DROP SILENT GRAPH <{copy}> ;\nADD DEFAULT TO <{copy}> ;\n"
        return rewrite_where(sparql, clause, keep_own=True, before=before) + f" ;\nDROP SILENT GRAPH <{copy}>"

    def export(self, fmt: str = "ttl", *, graph: str | None = None, include_ontology: bool = True) -> bytes:
        """Serialise the knowledge base (or one graph) in an RDF format.

        Parameters
        ----------
        fmt : str, optional
            A format name of :mod:`sss_kb.formats`: ttl, owl (RDF/XML), jsonld, nt, nq or trig.
        graph : str, optional
            Export this named graph alone.
        include_ontology : bool, optional
            Include the ontology graph.

        The OWL format (RDF/XML for Protégé) leaves out the provenance of the inferred facts, which is
        RDF reification and not OWL 2 DL; the other formats carry it.

        Returns
        -------
        data : bytes
            Triple formats merge the chosen graphs (and the default graph) into one graph.
        """
        syntax = rdf_format_for("", fmt)
        graphs = [graph] if graph else [g for g in self.graphs() if include_ontology or g != ONTOLOGY_GRAPH]
        if syntax.name == "owl" and not graph:
            # the rules' provenance is RDF reification, which OWL 2 DL reserves: Turtle and TriG carry it
            graphs = [g for g in graphs if g != INFERRED_PROVENANCE_GRAPH]
        quads = [q for g in graphs for q in self.store.quads_for_pattern(None, None, None, _graph_node(g))]
        kwargs = {"prefixes": _prefixes()} if syntax.prefixes else {}
        if syntax.quads:
            return ox.serialize(quads, format=syntax.oxigraph, **kwargs) or b""
        if not graph:
            quads += self.store.quads_for_pattern(None, None, None, ox.DefaultGraph())
        triples = list(dict.fromkeys(q.triple for q in quads))  # merged, first occurrence kept
        if ONTOLOGY_GRAPH in graphs:
            # the ontology's axioms are in the file: an import of it would send Protégé and the OWL API to the
            # network for what they already hold (and the field has no network)
            triples = [t for t in triples
                       if not (t.predicate == _OWL_IMPORTS and t.object.value.startswith(ONTOLOGY_IRI))]
        return ox.serialize(triples, format=syntax.oxigraph, **kwargs) or b""

    def data_graph(self, *, include_inferred: bool = False):
        """The asserted instance data (every ingest graph, plus the default graph) as an rdflib Graph.

        ``include_inferred`` adds the rules' inferred facts (not their provenance records).
        """
        import rdflib

        g = rdflib.Graph()
        names = [n for n in self.graphs()
                 if n not in (ONTOLOGY_GRAPH, INFERRED_PROVENANCE_GRAPH) and (include_inferred or n != INFERRED_GRAPH)]
        quads = [q for n in names for q in self.store.quads_for_pattern(None, None, None, ox.NamedNode(n))]
        quads += list(self.store.quads_for_pattern(None, None, None, ox.DefaultGraph()))
        if quads:
            g.parse(data=ox.serialize([q.triple for q in quads], format=ox.RdfFormat.N_TRIPLES), format="nt")
        return g


def _prefixes() -> dict[str, str]:
    from ..vocab import PREFIXES

    return dict(PREFIXES)


def _graph_node(graph: str) -> ox.NamedNode:
    """A graph's IRI as a named node; one that is not an absolute IRI raises KnowledgeBaseError naming it."""
    try:
        return ox.NamedNode(graph)
    except ValueError as exc:
        raise KnowledgeBaseError(f"graph name {graph!r} is not an absolute IRI: {exc}") from None


def _nodes(iris: list[str] | None, name: str) -> list[ox.NamedNode]:
    """Graph IRIs as named nodes; a bad one raises QueryError naming the parameter."""
    out = []
    for iri in iris or []:
        try:
            out.append(ox.NamedNode(iri))
        except ValueError as exc:
            raise QueryError(f"{name} {iri!r} is not an absolute IRI: {exc}") from None
    return out


def _lines(quads: list[ox.Quad]) -> list[str]:
    """Quads' triples as N-Triples statements without their final " ." (pyoxigraph's terms print as N-Triples)."""
    return [f"{q.subject} {q.predicate} {q.object}" for q in quads]


"""The remote back end: a SPARQL 1.1 store reached over HTTP, with the part of pyoxigraph's ``Store`` the
knowledge base uses.

The knowledge base (:class:`sss_kb.store.KnowledgeBase`) is written against one interface, the methods of
``pyoxigraph.Store`` it calls: ``query``, ``update``, ``load``, ``dump``, ``extend``, ``quads_for_pattern``,
``named_graphs``, ``contains_named_graph``, ``remove_graph``, iteration, ``len`` and ``flush``.
:class:`RemoteStore` implements them with the three protocols every SPARQL 1.1 store speaks:

- queries by the SPARQL 1.1 Protocol (a form POSTed to ``<url>/query``, which carries the dataset
  however many graphs it names); their results stream back and are parsed by Oxigraph as they are read,
  so a row limit stops the download;
- updates by the protocol too (``POST <url>/update``); one request is one transaction in the store;
- loads and dumps by the Graph Store HTTP Protocol (``<url>/store``): a TriG or N-Quads document POSTed to
  the dataset is one transaction, which is what an ingest's commit needs.

The endpoints are Oxigraph server's (``oxigraph serve``); other stores name them differently and take
them as keywords. The union of all graphs is asked with Oxigraph's ``union-default-graph`` parameter;
``union="graphs"`` lists the named graphs as ``default-graph-uri`` instead, which any store reads (its own
default graph is then left out). Anything the store answers with an error is raised with its message,
a store that does not answer as :class:`StoreUnavailable`.
"""

from __future__ import annotations

import io
from collections.abc import Iterable, Iterator
from urllib.parse import urlencode

import httpx
import pyoxigraph as ox

from .errors import KnowledgeBaseError

_RESULTS_JSON = "application/sparql-results+json"
_NTRIPLES = "application/n-triples"


class StoreUnavailable(KnowledgeBaseError):
    """The remote store does not answer, or answers with a server error; the message names it."""


class _Stream(io.RawIOBase):
    """A streamed HTTP response as a binary file for Oxigraph's parsers; closing it closes the response."""

    def __init__(self, response: httpx.Response):
        self._response = response
        self._chunks = response.iter_raw()
        self._pending = b""

    def readable(self) -> bool:
        return True

    def readinto(self, buffer) -> int:
        while not self._pending:
            try:
                self._pending = next(self._chunks)
            except StopIteration:
                self._response.close()   # the connection goes back to the pool; the reader reads 0 from now
                return 0
            except httpx.HTTPError as exc:
                self._response.close()
                raise StoreUnavailable(f"the store's answer broke off: {exc}") from None
        n = min(len(buffer), len(self._pending))
        buffer[:n] = self._pending[:n]
        self._pending = self._pending[n:]
        return n

    def close(self) -> None:
        self._response.close()
        super().close()


class GraphResult(list):
    """The triples a CONSTRUCT or DESCRIBE answered, read whole (a list of ``pyoxigraph.Triple``)."""


class RemoteStore:
    """A SPARQL 1.1 store over HTTP, used as the knowledge base's store.

    Parameters
    ----------
    url : str
        The store's base URL: ``http://host:7878`` for ``oxigraph serve``.
    query_endpoint, update_endpoint, store_endpoint : str, optional
        The three endpoints, when they are not ``<url>/query``, ``<url>/update`` and ``<url>/store``
        (Fuseki: ``/<dataset>/query``, ``/<dataset>/update``, ``/<dataset>/data``).
    union : {"oxigraph", "graphs"}, optional
        How a query reads the union of all graphs (see the module's notes).
    timeout_s : float, optional
        Seconds to wait for the store to connect and to send each part of an answer.
    headers : dict, optional
        Sent with every request (an ``Authorization`` header for a managed store).

    Examples
    --------
    >>> store = RemoteStore("http://127.0.0.1:7878/")
    >>> store.query_endpoint, store.store_endpoint
    ('http://127.0.0.1:7878/query', 'http://127.0.0.1:7878/store')
    >>> RemoteStore("ftp://example.org")
    Traceback (most recent call last):
    ...
    sss_kb.store.errors.KnowledgeBaseError: the store URL 'ftp://example.org' is not an http:// or https:// URL
    """

    def __init__(self, url: str, *, query_endpoint: str | None = None, update_endpoint: str | None = None,
                 store_endpoint: str | None = None, union: str = "oxigraph", timeout_s: float = 60.0,
                 headers: dict[str, str] | None = None):
        if not url.startswith(("http://", "https://")):
            raise KnowledgeBaseError(f"the store URL {url!r} is not an http:// or https:// URL")
        if union not in ("oxigraph", "graphs"):
            raise KnowledgeBaseError(f"union must be 'oxigraph' or 'graphs', not {union!r}")
        self.url = url.rstrip("/")
        self.query_endpoint = query_endpoint or self.url + "/query"
        self.update_endpoint = update_endpoint or self.url + "/update"
        self.store_endpoint = store_endpoint or self.url + "/store"
        self.union = union
        self._http = httpx.Client(timeout=httpx.Timeout(timeout_s), headers=headers or {})

    def __repr__(self) -> str:
        return f"RemoteStore({self.url!r})"

    # -- HTTP ---------------------------------------------------------------
    def _send(self, method: str, url: str, *, stream: bool = False, **kwargs) -> httpx.Response:
        request = self._http.build_request(method, url, **kwargs)
        try:
            response = self._http.send(request, stream=stream)
        except httpx.TimeoutException:
            raise StoreUnavailable(f"the store at {self.url} did not answer in time") from None
        except httpx.HTTPError as exc:
            raise StoreUnavailable(f"cannot reach the store at {self.url}: {exc}") from None
        if response.status_code < 400:
            return response
        message = (response.read() if stream else response.content).decode("utf-8", "replace").strip()
        response.close()
        if response.status_code > 500 or response.status_code in (401, 403, 408, 429):
            raise StoreUnavailable(f"the store at {self.url} answered {response.status_code}: {message}")
        if response.status_code == 500:   # Oxigraph's server: the request failed as it ran (nothing was written)
            raise RuntimeError(f"the store at {self.url} failed to run it: {message}")
        if response.status_code == 404:
            raise KnowledgeBaseError(f"the store at {self.url} has no {url}: {message}")
        # 400 is the store's word on the request itself: the caller names it as a syntax or data error
        raise SyntaxError(message or f"the store answered {response.status_code}")

    # -- SPARQL -------------------------------------------------------------
    def query(self, query: str, *, base_iri: str | None = None, use_default_graph_as_union: bool = False,
              default_graph=None, named_graphs=None):
        """The query's result as pyoxigraph's objects: ``QuerySolutions`` (read as it streams in),
        ``QueryBoolean``, or a :class:`GraphResult`."""
        params: list[tuple[str, str]] = []
        if default_graph is not None or named_graphs is not None:
            graphs = default_graph if isinstance(default_graph, list) else [default_graph] if default_graph else []
            for g in graphs:
                if isinstance(g, ox.DefaultGraph):
                    raise KnowledgeBaseError("the SPARQL protocol cannot name the default graph in a dataset")
                params.append(("default-graph-uri", g.value))
            params += [("named-graph-uri", g.value) for g in named_graphs or []]
        elif use_default_graph_as_union:
            if self.union == "oxigraph":
                params.append(("union-default-graph", ""))
            else:
                graphs = list(self.named_graphs())
                params += [("default-graph-uri", g.value) for g in graphs]
                params += [("named-graph-uri", g.value) for g in graphs]
        text = f"BASE <{base_iri}>\n{query}" if base_iri else query
        # a form, not the URL, carries the dataset: a knowledge base may have many graphs
        response = self._send("POST", self.query_endpoint, stream=True,
                              content=urlencode([("query", text), *params]).encode("ascii"),
                              headers={"content-type": "application/x-www-form-urlencoded",
                                       "accept": f"{_RESULTS_JSON}, {_NTRIPLES};q=0.9"})
        media = response.headers.get("content-type", "").split(";")[0].strip().lower()
        if media == _NTRIPLES:
            try:
                return GraphResult(ox.parse(response.read(), format=ox.RdfFormat.N_TRIPLES))
            finally:
                response.close()
        if media != _RESULTS_JSON:
            response.close()
            raise StoreUnavailable(f"the store at {self.url} answered a query as {media or 'no media type'}")
        return ox.parse_query_results(io.BufferedReader(_Stream(response)), format=ox.QueryResultsFormat.JSON)

    def update(self, update: str, *, base_iri: str | None = None) -> None:
        """Run an update as one request, which the store runs as one transaction."""
        text = f"BASE <{base_iri}>\n{update}" if base_iri else update
        self._send("POST", self.update_endpoint, content=text.encode("utf-8"),
                   headers={"content-type": "application/sparql-update"}).close()

    # -- the Graph Store Protocol -------------------------------------------
    def load(self, input: bytes, format: ox.RdfFormat, *, to_graph=None, lenient: bool = False) -> None:
        """POST a document to the dataset (or to ``to_graph``): one transaction in the store. Its relative
        IRIs resolve against the graph's name, as the Graph Store Protocol says."""
        params: list[tuple[str, str]] = _target(to_graph) if to_graph is not None else []
        if lenient:
            params.append(("lenient", ""))
        self._send("POST", self.store_endpoint, params=params, content=bytes(input),
                   headers={"content-type": format.media_type}).close()

    def extend(self, quads: Iterable[ox.Quad]) -> None:
        """Add quads in one transaction."""
        data = ox.serialize(list(quads), format=ox.RdfFormat.N_QUADS) or b""
        if data:
            self.load(data, ox.RdfFormat.N_QUADS)

    def dump(self, *, format: ox.RdfFormat, from_graph=None) -> bytes:
        """One graph (``from_graph``) or the whole dataset, serialised by the store."""
        params = _target(from_graph) if from_graph is not None else []
        response = self._send("GET", self.store_endpoint, params=params, headers={"accept": format.media_type})
        return response.content

    def quads_for_pattern(self, subject, predicate, object, graph_name=None) -> Iterator[ox.Quad]:
        """The quads matching a pattern (None matches anything); a whole graph is read as one dump."""
        if subject is None and predicate is None and object is None and graph_name is None:
            return iter(self)
        if subject is None and predicate is None and object is None:
            data = self.dump(format=ox.RdfFormat.N_TRIPLES, from_graph=graph_name) \
                if isinstance(graph_name, ox.DefaultGraph) or self.contains_named_graph(graph_name) else b""
            return iter([ox.Quad(t.subject, t.predicate, t.object, graph_name)
                         for t in ox.parse(data, format=ox.RdfFormat.N_TRIPLES)])
        terms = {"s": subject, "p": predicate, "o": object}
        pattern = " ".join(str(t) if t is not None else f"?{k}" for k, t in terms.items())
        if graph_name is None:
            where = f"{{ {pattern} BIND(<urn:sss:default-graph> AS ?g) }} UNION {{ GRAPH ?g {{ {pattern} }} }}"
        elif isinstance(graph_name, ox.DefaultGraph):
            where = pattern
        else:
            where = f"GRAPH {graph_name} {{ {pattern} }}"
        rows = self.query(f"SELECT * WHERE {{ {where} }}")
        out = []
        for row in rows:
            s, p, o = (terms[k] if terms[k] is not None else row[k] for k in "spo")
            g = graph_name if graph_name is not None else row["g"]
            if isinstance(g, ox.NamedNode) and g.value == "urn:sss:default-graph":
                g = ox.DefaultGraph()
            out.append(ox.Quad(s, p, o, g))
        return iter(out)

    def __iter__(self) -> Iterator[ox.Quad]:
        """Every quad of the store, from one dump of the dataset."""
        return iter(list(ox.parse(self.dump(format=ox.RdfFormat.N_QUADS), format=ox.RdfFormat.N_QUADS)))

    def named_graphs(self) -> Iterator[ox.NamedNode]:
        """The store's named graphs (Oxigraph's empty ones too: it keeps them, as SPARQL's GRAPH ?g {} shows)."""
        return iter([row[0] for row in self.query("SELECT ?g WHERE { GRAPH ?g { } }")])

    def contains_named_graph(self, graph_name: ox.NamedNode) -> bool:
        """Whether the store has the named graph, empty or not (as SPARQL's ``GRAPH <g> {}`` sees it; a Graph
        Store Protocol HEAD would do, but Oxigraph's server answers a HEAD of a missing graph with a body)."""
        return bool(self.query(f"ASK {{ GRAPH {graph_name} {{ }} }}"))

    def remove_graph(self, graph_name: ox.NamedNode) -> None:
        self.update(f"DROP SILENT GRAPH {graph_name}")

    def __len__(self) -> int:
        rows = self.query("SELECT (COUNT(*) AS ?n) WHERE { { ?s ?p ?o } UNION { GRAPH ?g { ?s ?p ?o } } }")
        return int(next(iter(rows))[0].value)

    def flush(self) -> None:
        """Nothing to do: the store persists its own writes."""

    def close(self) -> None:
        self._http.close()


def _target(graph) -> list[tuple[str, str]]:
    """The Graph Store Protocol's parameter for a graph: ``default`` or ``graph=IRI``."""
    return [("default", "")] if isinstance(graph, ox.DefaultGraph) else [("graph", graph.value)]

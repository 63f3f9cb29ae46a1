"""The SPARQL 1.1 Protocol: ``GET|POST /sparql`` for queries, ``POST /update`` for updates.

As the Recommendation says: a query by GET, by a POSTed form or by a POSTed ``application/sparql-query``
body; an update by a form or an ``application/sparql-update`` body. The dataset parameters
(``default-graph-uri``, ``named-graph-uri``; ``using-graph-uri``, ``using-named-graph-uri``) replace
the request's own dataset, and an update that names both is refused. Relative IRIs resolve against
the endpoint's URL. A query past the server's time limit is answered 503 and its reading stops at
the next row Oxigraph finds (a query that finds none, or a SELECT with a small LIMIT, which Oxigraph
writes whole, goes on in its thread until it ends); one past the row limit is answered 413. SERVICE
and LOAD are refused (400): they would make the server fetch any URL a request names. Answers are
negotiated from the Accept header with its q-values: SELECT results as SPARQL JSON, XML, CSV or TSV,
ASK results as JSON or XML, CONSTRUCT and DESCRIBE graphs as Turtle, N-Triples, RDF/XML or JSON-LD,
and 406 when none of them is acceptable. GET ``/sparql`` without a query answers the service
description.
"""

from __future__ import annotations

import asyncio
import functools
import threading
import time
from collections.abc import Mapping, Sequence
from urllib.parse import parse_qsl

import pyoxigraph as ox
from fastapi import APIRouter, Depends, HTTPException, Request, Response
from starlette.concurrency import run_in_threadpool

from ... import __version__
from ...formats import (
    FORM_TYPE,
    SPARQL_QUERY_TYPE,
    SPARQL_UPDATE_TYPE,
    negotiate,
    rdf_format,
    rdf_format_for_media_type,
    rdf_formats,
    results_format,
    results_format_for_media_type,
    results_formats,
)
from ...results import is_graph, serialize_result, solutions_json
from ...store import KnowledgeBase
from ...store.sparql_text import fetching_keyword, solution_limit
from ..answers import KeptAnswers, repeatable
from ..auth import require_write
from ..bodies import checked_request, content_type, read_body, request_body_doc
from ..deps import Limits, get_kb, get_limits, get_query_threads
from ..errors import problem, problems
from ..query_threads import QueryThreads
from ..quick_queries import REMEMBERED_CHARS, QuickQueries

router = APIRouter(tags=["sparql"])

SELECT_TYPES = [m for f in results_formats() if f.oxigraph is not None for m in f.media_types]
# SPARQL's CSV and TSV results are tables of bindings: an ASK has none
ASK_TYPES = [m for f in results_formats() if f.name in ("json", "xml") for m in f.media_types]
GRAPH_TYPES = [m for f in rdf_formats(exportable=True, quads=False) for m in f.media_types]
DEFAULT_RESULT_TYPE = results_format("json").media_type
DEFAULT_GRAPH_TYPE = rdf_format("ttl").media_type
_ANSWERS = {200: {"description": "SELECT and ASK results, or the CONSTRUCT / DESCRIBE graph",
                  "content": {m: {} for m in SELECT_TYPES + GRAPH_TYPES}}}
_DATASET = ("default-graph-uri", "named-graph-uri")
# A SELECT whose own LIMIT is at most this is written whole by Oxigraph, without a Python object per
# term; its writing cannot be stopped at the time limit, and it is short.
_WHOLE_ROWS = 10_000
_USING = ("using-graph-uri", "using-named-graph-uri")


class NotAcceptable(Exception):
    """An Accept header that names none of the media types the answer can take."""

    def __init__(self, accept: str, offered: list[str]):
        super().__init__(f"cannot answer in any of the media types accepted ({accept}); this answer can be "
                         f"{', '.join(offered)}")


def _choose(accept: str, offered: list[str], default: str) -> str:
    chosen = _negotiated(accept, tuple(offered), default)
    if chosen is None:
        raise NotAcceptable(accept, offered)
    return chosen


@functools.lru_cache(maxsize=256)   # clients send the same few Accept headers
def _negotiated(accept: str, offered: tuple[str, ...], default: str) -> str | None:
    return negotiate(accept, offered, default)


class OverLimit(Exception):
    """A query that runs past the server's time or row limit: it is stopped, and answered with ``status``."""

    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status


def _timeout_message(limits: Limits) -> str:
    return (f"the query ran longer than {limits.query_timeout_s:g} s and was stopped; narrow it or add a LIMIT "
            "(sss serve --query-timeout)")


def _read_within(items, limits: Limits, what: str, stop: threading.Event | None) -> list:
    """The items of a lazy result, read while the query stays within the row limit and is not told to stop;
    Oxigraph computes them as they are read, so stopping the reading stops the query."""
    out = []
    for k, item in enumerate(items):
        if k >= limits.max_result_rows:
            raise OverLimit(413, f"the query has more than {limits.max_result_rows} {what}; add a LIMIT or narrow "
                                 "it (sss serve --max-rows)")
        if k % 256 == 0 and stop is not None and stop.is_set():
            raise OverLimit(503, _timeout_message(limits))
        out.append(item)
    return out


async def run_query(kb: KnowledgeBase, query: str, accept: str, dataset: Mapping[str, Sequence[str]],
                    base_iri: str, limits: Limits, threads: QueryThreads,
                    quick: QuickQueries | None = None, kept: KeptAnswers | None = None) -> Response:
    """:func:`answer` on one of the server's query threads, answered 503 at the server's time limit even
    while Oxigraph is still looking for a first row; the thread's reading then stops at the next row it
    finds, and a new thread takes its place meanwhile. The same request on the same data is answered
    from ``kept`` (:mod:`sss_kb.api.answers`), or waits for the same request already running; a request
    ``quick`` has seen finish in a moment on the same data is answered on the event loop
    (:mod:`sss_kb.api.quick_queries`)."""
    if kb.remote or len(query) > REMEMBERED_CHARS:
        quick = kept = None
    key = (query, accept, tuple(tuple(dataset.get(k, ())) for k in _DATASET), base_iri)
    generation = kb.generation   # before the query reads the store
    if kept is not None:
        hit = kept.get(key, generation)
        if hit is None and (running := kept.running(key, generation)) is not None:
            try:
                hit = await asyncio.wait_for(asyncio.shield(running), limits.query_timeout_s)
            except TimeoutError:
                return problem(503, _timeout_message(limits))
        if hit is not None:
            return Response(hit[0], media_type=hit[1])
        if not repeatable(query):
            kept = None
    if kept is None:
        return await _run_query(kb, query, accept, dataset, base_iri, limits, threads, quick, key, generation)
    landed = None
    running = kept.start(key, generation)
    try:
        response = await _run_query(kb, query, accept, dataset, base_iri, limits, threads, quick, key, generation)
        if response.status_code == 200:
            landed = (bytes(response.body), response.media_type)
            kept.put(key, generation, *landed)
        return response
    finally:
        kept.finish(key, generation, running, landed)   # the requests waiting on it run it themselves on None


async def _run_query(kb: KnowledgeBase, query: str, accept: str, dataset: Mapping[str, Sequence[str]],
                     base_iri: str, limits: Limits, threads: QueryThreads, quick: QuickQueries | None,
                     key: tuple, generation: int) -> Response:
    if quick is not None and quick.allows(key, generation, limits.max_result_rows):
        started = time.thread_time()
        response, _ = answer(kb, query, accept, dataset, base_iri, limits, whole=True)
        if time.thread_time() - started > quick.inline_s:
            quick.forget(key)
        return response
    stop = threading.Event()

    def work() -> Response:
        started = time.thread_time()
        response, rows = answer(kb, query, accept, dataset, base_iri, limits, stop)
        if quick is not None and rows is not None:
            quick.measured(key, generation, time.thread_time() - started, rows)
        return response

    try:
        return await threads.run(work, timeout=limits.query_timeout_s)
    except TimeoutError:
        stop.set()
        return problem(503, _timeout_message(limits))


def answer(kb: KnowledgeBase, query: str, accept: str, dataset: Mapping[str, Sequence[str]], base_iri: str,
           limits: Limits, stop: threading.Event | None = None, *, whole: bool = False) -> tuple[Response, int | None]:
    """Run ``query`` over ``dataset`` (the protocol's graph parameters) within the server's limits, and
    serialise its result in the media type ``accept`` prefers; 406 when it accepts none.

    Returns the response and the rows (or triples) it holds, or at most holds; None for an error, or for
    rows not counted. SELECT results go whole to Oxigraph's serialiser, uncounted, when ``whole`` says
    the query is known to answer few or when its own LIMIT is small (``_WHOLE_ROWS``); else they are read
    row by row, within the row limit and until ``stop`` is set, and then written.
    """
    # pyoxigraph's results must be consumed in the thread that made them: this runs whole in one thread
    given = any(dataset.get(k) for k in _DATASET)
    result = kb.query(query, default_graphs=dataset.get("default-graph-uri", []) if given else None,
                      named_graphs=dataset.get("named-graph-uri", []) if given else None, base_iri=base_iri)
    try:
        if is_graph(result):
            fmt = rdf_format_for_media_type(_choose(accept, GRAPH_TYPES, DEFAULT_GRAPH_TYPE))
            triples = _read_within(result, limits, "triples", stop)
            return Response(ox.serialize(triples, format=fmt.oxigraph) or b"", media_type=fmt.media_type), len(triples)
        if isinstance(result, ox.QueryBoolean):
            fmt = results_format_for_media_type(_choose(accept, ASK_TYPES, DEFAULT_RESULT_TYPE))
            return Response(serialize_result(result, fmt.name), media_type=fmt.media_type), 1
        fmt = results_format_for_media_type(_choose(accept, SELECT_TYPES, DEFAULT_RESULT_TYPE))
        most = solution_limit(query)
        if whole or (most is not None and most <= min(limits.max_result_rows, _WHOLE_ROWS)):
            return Response(result.serialize(format=fmt.oxigraph), media_type=fmt.media_type), most
        variables = [v.value for v in result.variables]
        rows = _read_within(([sol[v] for v in variables] for sol in result), limits, "rows", stop)
        body = solutions_json(variables, rows)
        if fmt.name != "json":   # Oxigraph's own writer, from the rows read
            body = ox.parse_query_results(body, format=ox.QueryResultsFormat.JSON).serialize(format=fmt.oxigraph)
        return Response(body, media_type=fmt.media_type), len(rows)
    except NotAcceptable as exc:
        return problem(406, str(exc)), None
    except OverLimit as exc:
        return problem(exc.status, str(exc)), None


def _one(params: list[tuple[str, str]], name: str, limits: Limits) -> str:
    """The request's one ``name`` parameter: 400 when it is missing or given twice, or when it would make
    the server fetch a URL (SERVICE, LOAD)."""
    values = [v for k, v in params if k == name]
    if len(values) > 1:
        raise HTTPException(400, f"{len(values)} '{name}' parameters: the protocol takes exactly one")
    text = checked_request(values[0] if values else None, name, limits)
    keyword = fetching_keyword(text)
    if keyword:
        raise HTTPException(400, f"{keyword} is refused: this server does not fetch URLs a request names "
                                 "(load documents with POST /graphs instead)")
    return text


def _lists(params: list[tuple[str, str]], names: tuple[str, ...]) -> dict[str, list[str]]:
    return {n: [v for k, v in params if k == n] for n in names}


def _charset_is_utf8(request: Request) -> None:
    for param in request.headers.get("content-type", "").split(";")[1:]:
        key, _, value = param.partition("=")
        if key.strip().lower() == "charset" and value.strip().strip('"').lower() not in ("utf-8", "utf8"):
            raise HTTPException(415, f"the body's charset is {value.strip()}; the SPARQL protocol takes UTF-8")


def _text(raw: bytes, what: str) -> str:
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise HTTPException(400, f"the {what} is not UTF-8: byte {exc.start} cannot be read") from None


async def _posted(request: Request, field: str, media: str, limits: Limits) -> list[tuple[str, str]]:
    """The parameters of a POSTed SPARQL request: the URL's, and the form's or the body as ``field``."""
    ctype = content_type(request)
    params = list(request.query_params.multi_items())
    if ctype not in (media, FORM_TYPE):
        raise HTTPException(415, f"send the {field} as {media} or {FORM_TYPE}, not {ctype or 'no content type'}")
    _charset_is_utf8(request)
    raw = await read_body(request, limits.max_body_bytes)
    if ctype == media:
        if any(k == field for k, _ in params):
            raise HTTPException(400, f"a '{field}' parameter in the URL beside the {field} in the body")
        return params + [(field, _text(raw, field))]
    return params + parse_qsl(_text(raw, "form"), keep_blank_values=True)


def _endpoint(request: Request, path: str) -> str:
    """This endpoint's URL as the request reached it: the base of its relative IRIs."""
    scope = request.scope
    server = scope.get("server")
    return _endpoint_url(scope.get("scheme", "http"), request.headers.get("host"),
                         tuple(server) if server else None, scope.get("root_path", ""), path)


@functools.lru_cache(maxsize=256)
def _endpoint_url(scheme: str, host: str | None, server: tuple | None, root_path: str, path: str) -> str:
    # Starlette's base_url (which checks the Host header), built once per host a client names
    headers = [(b"host", host.encode("latin-1"))] if host is not None else []
    scope = {"type": "http", "scheme": scheme, "server": server, "root_path": root_path, "path": path,
             "query_string": b"", "headers": headers}
    return str(Request(scope).base_url).rstrip("/") + path


@router.get("/sparql", response_class=Response, responses={
    **_ANSWERS, **problems(400, 406, 413, 422, 503)})
async def query_get(request: Request, kb: KnowledgeBase = Depends(get_kb), limits: Limits = Depends(get_limits),
                    threads: QueryThreads = Depends(get_query_threads)) -> Response:
    """A SPARQL 1.1 query in the ``query`` parameter, over the union of all graphs unless the query
    (FROM) or ``default-graph-uri`` / ``named-graph-uri`` name its dataset. Without ``query``: the
    SPARQL service description."""
    params = list(request.query_params.multi_items())
    if not any(k == "query" for k, _ in params):
        return _service_description(request)
    text = _one(params, "query", limits)
    return await run_query(kb, text, request.headers.get("accept", ""), _lists(params, _DATASET),
                           _endpoint(request, "/sparql"), limits, threads, request.app.state.quick_queries,
                           request.app.state.kept_answers)


@router.post("/sparql", response_class=Response, responses={**_ANSWERS, **problems(400, 406, 413, 415, 503)},
             openapi_extra={"requestBody": request_body_doc("query", SPARQL_QUERY_TYPE)})
async def query_post(request: Request, kb: KnowledgeBase = Depends(get_kb), limits: Limits = Depends(get_limits),
                     threads: QueryThreads = Depends(get_query_threads)) -> Response:
    """A SPARQL 1.1 query as the request body, or as the ``query`` field of a form; the dataset
    parameters in the URL or the form."""
    params = await _posted(request, "query", SPARQL_QUERY_TYPE, limits)
    text = _one(params, "query", limits)
    return await run_query(kb, text, request.headers.get("accept", ""), _lists(params, _DATASET),
                           _endpoint(request, "/sparql"), limits, threads, request.app.state.quick_queries,
                           request.app.state.kept_answers)


@router.post("/update", status_code=204, response_class=Response, dependencies=[Depends(require_write)],
             responses={204: {"description": "The update was applied, as one transaction"},
                        **problems(400, 401, 403, 413, 415)},
             openapi_extra={"requestBody": request_body_doc("update", SPARQL_UPDATE_TYPE)})
async def update(request: Request, kb: KnowledgeBase = Depends(get_kb),
                 limits: Limits = Depends(get_limits)) -> Response:
    """A SPARQL 1.1 Update as the request body, or as the ``update`` field of a form. Each WHERE reads
    the union of all graphs, unless the update (USING, WITH) or ``using-graph-uri`` /
    ``using-named-graph-uri`` name its dataset; naming it both ways is a 400."""
    params = await _posted(request, "update", SPARQL_UPDATE_TYPE, limits)
    text = _one(params, "update", limits)
    using = _lists(params, _USING)
    given = any(using.values())
    await run_in_threadpool(kb.update, text, using_graphs=using["using-graph-uri"] if given else None,
                            using_named_graphs=using["using-named-graph-uri"] if given else None,
                            base_iri=_endpoint(request, "/update"))
    return Response(status_code=204)


def _service_description(request: Request) -> Response:
    """The SPARQL 1.1 Service Description of this endpoint, in the RDF format Accept prefers."""
    endpoint = _endpoint(request, "/sparql")
    sd = "http://www.w3.org/ns/sparql-service-description#"
    formats = "".join(f" , <http://www.w3.org/ns/formats/{n}>" for n in (
        "SPARQL_Results_JSON", "SPARQL_Results_XML", "SPARQL_Results_CSV", "SPARQL_Results_TSV", "Turtle",
        "N-Triples", "RDF_XML", "JSON-LD"))[3:]
    description = (f"SSS knowledge base {__version__}: the default graph is the union of all graphs; "
                   f"updates go to {_endpoint(request, '/update')}")
    text = f"""@prefix sd: <{sd}> .
<{endpoint}#service> a sd:Service ;
    sd:endpoint <{endpoint}> ;
    sd:supportedLanguage sd:SPARQL11Query , sd:SPARQL11Update ;
    sd:feature sd:UnionDefaultGraph ;
    sd:resultFormat {formats} ;
    sd:defaultEntailmentRegime <http://www.w3.org/ns/entailment/Simple> ;
    <http://purl.org/dc/terms/description> "{description}" .
"""
    try:
        fmt = rdf_format_for_media_type(_choose(request.headers.get("accept", ""), GRAPH_TYPES, DEFAULT_GRAPH_TYPE))
    except NotAcceptable as exc:
        return problem(406, str(exc))
    triples = list(ox.parse(text.encode("utf-8"), format=ox.RdfFormat.TURTLE))
    prefixes = {"sd": sd} if fmt.prefixes else None
    return Response(ox.serialize(triples, format=fmt.oxigraph, prefixes=prefixes), media_type=fmt.media_type)

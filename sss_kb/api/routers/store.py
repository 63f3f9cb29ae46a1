"""The SPARQL 1.1 Graph Store HTTP Protocol at ``/store``: one graph read or written whole.

A graph is named indirectly, ``/store?graph=IRI`` (``/store?default`` for the default graph), or
directly: the IRI of ``/store/any/path`` is that URL itself. GET and HEAD read it (404 when it does
not exist), PUT replaces it by the body, POST adds the body to it (each part of a ``multipart/form-data`` body), DELETE
drops it; each write is one transaction and needs the write token. POST to ``/store`` itself makes
a new graph and answers 201 with its IRI in ``Location``. A write answers 201 when it made the
graph, else 204. Bodies are triple formats named by their Content-Type; answers are negotiated
from Accept (Turtle by default). The graphs SSS keeps itself (ontology, site, inferred facts) are
read-only here.
"""

from __future__ import annotations

import email.parser
import email.policy
import uuid

from fastapi import APIRouter, Depends, HTTPException, Query, Request, Response
from starlette.concurrency import run_in_threadpool

from ...formats import rdf_format_for_media_type, rdf_formats
from ...store import KnowledgeBase
from ..auth import require_write
from ..bodies import content_type, read_body
from ..deps import Limits, get_kb, get_limits
from ..errors import problem, problems
from .sparql import DEFAULT_GRAPH_TYPE, GRAPH_TYPES, NotAcceptable, _choose

router = APIRouter(tags=["graph store"])

BODY_TYPES = [m for f in rdf_formats(quads=False) for m in f.media_types]
_READ = {200: {"description": "The graph", "content": {m: {} for m in GRAPH_TYPES}}, **problems(400, 404, 406, 422)}
_WRITE = {201: {"description": "The graph was made"}, 204: {"description": "The graph was written"},
          **problems(400, 401, 403, 413, 415, 422)}
# a JSON-LD document is JSON (an object or a list), the others are text
_BODY = {"requestBody": {"required": True, "content": {
    m: {"schema": {} if m.endswith("json") else {"type": "string"}} for m in BODY_TYPES}}}
_GRAPH = Query(None, description="the graph's IRI (indirect identification)", json_schema_extra={"format": "iri"})
_DEFAULT = Query(None, description="present (empty) for the default graph, in place of graph")


def _indirect(request: Request) -> tuple[bool, str | None]:
    """(named, graph) from ``?graph=`` or ``?default``: named is False when neither is given."""
    params = request.query_params
    graphs = params.getlist("graph")
    if "default" in params and graphs:
        raise HTTPException(400, "give ?graph=IRI or ?default, not both")
    if len(graphs) > 1:
        raise HTTPException(400, f"{len(graphs)} 'graph' parameters: name one graph")
    if graphs:
        return True, graphs[0]
    return ("default" in params), None


def _direct(request: Request) -> str:
    return str(request.url.replace(query=""))


def _body_format(ctype: str) -> str:
    if ctype not in BODY_TYPES:
        raise HTTPException(415, f"send the graph as one of {', '.join(BODY_TYPES)} (got {ctype or 'no content type'})")
    return rdf_format_for_media_type(ctype).name


async def _documents(request: Request, limits: Limits) -> list[tuple[bytes, str]]:
    """The request body as RDF documents: one, or one per part of a ``multipart/form-data`` body."""
    ctype = content_type(request)
    data = await read_body(request, limits.max_body_bytes)
    if ctype != "multipart/form-data":
        return [(data, _body_format(ctype))]
    head = f"Content-Type: {request.headers['content-type']}\r\n\r\n".encode()
    message = email.parser.BytesParser(policy=email.policy.HTTP).parsebytes(head + data)
    if not message.is_multipart():
        raise HTTPException(400, "a multipart/form-data body without its parts (is the boundary right?)")
    return [(part.get_payload(decode=True) or b"", _body_format(part.get_content_type()))
            for part in message.iter_parts()]


async def _read(kb: KnowledgeBase, graph: str | None, request: Request) -> Response:
    if not await run_in_threadpool(kb.has_graph, graph):
        return problem(404, f"no graph <{graph}> in the store")
    try:
        fmt = rdf_format_for_media_type(_choose(request.headers.get("accept", ""), GRAPH_TYPES, DEFAULT_GRAPH_TYPE))
    except NotAcceptable as exc:
        return problem(406, str(exc))
    if request.method == "HEAD":
        return Response(media_type=fmt.media_type)
    body = await run_in_threadpool(kb.graph_document, graph, fmt.name)
    return Response(body, media_type=fmt.media_type)


async def _put(kb, graph, request, limits) -> Response:
    fmt = _body_format(content_type(request))
    data = await read_body(request, limits.max_body_bytes)
    created = await run_in_threadpool(kb.put_graph, graph, data, fmt, base_iri=graph or _direct(request))
    return Response(status_code=201 if created else 204)


async def _post(kb, graph, request, limits) -> Response:
    docs = await _documents(request, limits)
    created = await run_in_threadpool(kb.post_graph, graph, docs, base_iri=graph or _direct(request))
    return Response(status_code=201 if created else 204)


async def _delete(kb, graph) -> Response:
    if not await run_in_threadpool(kb.delete_graph, graph):
        return problem(404, f"no graph <{graph}> in the store")
    return Response(status_code=204)


@router.head("/store", response_class=Response, responses=_READ, operation_id="head_indirect",
             summary="Head Indirect")
@router.get("/store", response_class=Response, responses=_READ)
async def read_indirect(request: Request, graph: str | None = _GRAPH, default: str | None = _DEFAULT,
                        kb: KnowledgeBase = Depends(get_kb)) -> Response:
    """The graph ``?graph=IRI``, or the default graph with ``?default``."""
    named, graph = _indirect(request)   # from the raw parameters: ?graph may repeat, ?default has no value
    if not named:
        raise HTTPException(400, "name the graph: ?graph=IRI or ?default")
    return await _read(kb, graph, request)


@router.put("/store", response_class=Response, responses=_WRITE, openapi_extra=_BODY,
            dependencies=[Depends(require_write)])
async def put_indirect(request: Request, graph: str | None = _GRAPH, default: str | None = _DEFAULT,
                       kb: KnowledgeBase = Depends(get_kb), limits: Limits = Depends(get_limits)) -> Response:
    """Replace the graph ``?graph=IRI`` (or ``?default``) by the body."""
    named, graph = _indirect(request)   # from the raw parameters: ?graph may repeat, ?default has no value
    if not named:
        raise HTTPException(400, "name the graph: ?graph=IRI or ?default")
    return await _put(kb, graph, request, limits)


@router.post("/store", response_class=Response, responses=_WRITE, openapi_extra=_BODY,
             dependencies=[Depends(require_write)])
async def post_indirect(request: Request, graph: str | None = _GRAPH, default: str | None = _DEFAULT,
                        kb: KnowledgeBase = Depends(get_kb), limits: Limits = Depends(get_limits)) -> Response:
    """Add the body to the graph ``?graph=IRI`` (or ``?default``); without either, to a new graph whose IRI
    the answer's ``Location`` gives."""
    named, graph = _indirect(request)   # from the raw parameters: ?graph may repeat, ?default has no value
    if named:
        return await _post(kb, graph, request, limits)
    graph = f"{str(request.base_url).rstrip('/')}/store/{uuid.uuid4().hex}"
    docs = await _documents(request, limits)
    await run_in_threadpool(kb.post_graph, graph, docs, base_iri=graph)
    return Response(status_code=201, headers={"Location": graph})


@router.delete("/store", response_class=Response, dependencies=[Depends(require_write)],
               responses={204: {"description": "The graph was dropped"}, **problems(400, 401, 403, 404, 422)})
async def delete_indirect(request: Request, graph: str | None = _GRAPH, default: str | None = _DEFAULT,
                         kb: KnowledgeBase = Depends(get_kb)) -> Response:
    """Drop the graph ``?graph=IRI``, or empty the default graph with ``?default``."""
    named, graph = _indirect(request)   # from the raw parameters: ?graph may repeat, ?default has no value
    if not named:
        raise HTTPException(400, "name the graph: ?graph=IRI or ?default")
    return await _delete(kb, graph)


@router.head("/store/{path:path}", response_class=Response, responses=_READ, operation_id="head_direct",
             summary="Head Direct")
@router.get("/store/{path:path}", response_class=Response, responses=_READ)
async def read_direct(request: Request, path: str, kb: KnowledgeBase = Depends(get_kb)) -> Response:
    """The graph whose IRI is this URL."""
    return await _read(kb, _direct(request), request)


@router.put("/store/{path:path}", response_class=Response, responses=_WRITE, openapi_extra=_BODY,
            dependencies=[Depends(require_write)])
async def put_direct(request: Request, path: str, kb: KnowledgeBase = Depends(get_kb),
                     limits: Limits = Depends(get_limits)) -> Response:
    """Replace the graph whose IRI is this URL by the body."""
    return await _put(kb, _direct(request), request, limits)


@router.post("/store/{path:path}", response_class=Response, responses=_WRITE, openapi_extra=_BODY,
             dependencies=[Depends(require_write)])
async def post_direct(request: Request, path: str, kb: KnowledgeBase = Depends(get_kb),
                      limits: Limits = Depends(get_limits)) -> Response:
    """Add the body to the graph whose IRI is this URL."""
    return await _post(kb, _direct(request), request, limits)


@router.delete("/store/{path:path}", response_class=Response, dependencies=[Depends(require_write)],
               responses={204: {"description": "The graph was dropped"}, **problems(400, 401, 403, 404, 422)})
async def delete_direct(request: Request, path: str, kb: KnowledgeBase = Depends(get_kb)) -> Response:
    """Drop the graph whose IRI is this URL."""
    return await _delete(kb, _direct(request))

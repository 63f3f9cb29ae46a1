"""The SPARQL 1.1 Protocol: ``GET|POST /sparql`` for queries, ``POST /update`` for updates.

Answers are negotiated from the Accept header (:func:`sss_kb.formats.negotiate`):
SELECT and ASK results in one of the registered results formats, CONSTRUCT and
DESCRIBE graphs in one of the exportable triple formats.
"""

from __future__ import annotations

import pyoxigraph as ox
from fastapi import APIRouter, Depends, Request, Response
from starlette.concurrency import run_in_threadpool

from ...formats import (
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
from ...results import serialize_result
from ...store import KnowledgeBase
from ..bodies import checked_request, posted_request, request_body_doc
from ..deps import Limits, get_kb, get_limits
from ..errors import problems

router = APIRouter(tags=["sparql"])

RESULT_TYPES = [m for f in results_formats() for m in f.media_types]
GRAPH_TYPES = [m for f in rdf_formats(exportable=True, quads=False) for m in f.media_types]
DEFAULT_RESULT_TYPE = results_format("json").media_type
DEFAULT_GRAPH_TYPE = rdf_format("ttl").media_type
_ANSWERS = {200: {"description": "SELECT and ASK results, or the CONSTRUCT / DESCRIBE graph",
                  "content": {m: {} for m in RESULT_TYPES + GRAPH_TYPES}}}


def answer(kb: KnowledgeBase, query: str, accept: str) -> Response:
    """Run ``query`` and serialise its result in the media type ``accept`` asks for."""
    # pyoxigraph's results must be consumed in the thread that made them: run this whole in the threadpool
    result = kb.query(query)
    if isinstance(result, ox.QueryTriples):
        fmt = rdf_format_for_media_type(negotiate(accept, GRAPH_TYPES, DEFAULT_GRAPH_TYPE))
        return Response(ox.serialize(list(result), format=fmt.oxigraph) or b"", media_type=fmt.media_type)
    fmt = results_format_for_media_type(negotiate(accept, RESULT_TYPES, DEFAULT_RESULT_TYPE))
    return Response(serialize_result(result, fmt.name), media_type=fmt.media_type)


@router.get("/sparql", response_class=Response, responses={**_ANSWERS, **problems(400, 413, 422)})
async def query_get(request: Request, query: str | None = None, kb: KnowledgeBase = Depends(get_kb),
                    limits: Limits = Depends(get_limits)) -> Response:
    """A SPARQL 1.1 query in the ``query`` parameter, over the union of all graphs."""
    text = checked_request(query, "query", limits)
    return await run_in_threadpool(answer, kb, text, request.headers.get("accept", ""))


@router.post("/sparql", response_class=Response, responses={**_ANSWERS, **problems(400, 413, 415)},
             openapi_extra={"requestBody": request_body_doc("query", SPARQL_QUERY_TYPE)})
async def query_post(request: Request, kb: KnowledgeBase = Depends(get_kb),
                     limits: Limits = Depends(get_limits)) -> Response:
    """A SPARQL 1.1 query as the request body, or as the ``query`` field of a form."""
    text = await posted_request(request, "query", SPARQL_QUERY_TYPE, limits)
    return await run_in_threadpool(answer, kb, text, request.headers.get("accept", ""))


@router.post("/update", status_code=204, response_class=Response,
             responses={204: {"description": "The update was applied, as one transaction"},
                        **problems(400, 413, 415)},
             openapi_extra={"requestBody": request_body_doc("update", SPARQL_UPDATE_TYPE)})
async def update(request: Request, kb: KnowledgeBase = Depends(get_kb),
                 limits: Limits = Depends(get_limits)) -> Response:
    """A SPARQL 1.1 Update as the request body, or as the ``update`` field of a form."""
    text = await posted_request(request, "update", SPARQL_UPDATE_TYPE, limits)
    await run_in_threadpool(kb.update, text)
    return Response(status_code=204)

"""``GET /sparql?query=…`` answered before FastAPI's routing: the command post's most frequent request.

FastAPI's routing, dependency solving and handler wrapping cost more than the SPARQL engine does on a
typical command-post query (``bench/server_load.py`` has the figures, and ``SSS_QUERY_FAST_PATH=0``
turns this off to compare). This ASGI middleware answers a GET of ``/sparql`` that carries a query
with the route's own functions (:func:`sss_kb.api.routers.sparql.run_query` and the checks before it)
and the same error answers. Whatever it does not answer itself goes on to the route unchanged: a
missing or refused token, no query (the service description), a malformed request. It sits inside
the server's error and CORS middleware, so those apply to it as to every route.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from types import MappingProxyType
from urllib.parse import parse_qsl

from fastapi import HTTPException, Request

from ..store import KnowledgeBaseError
from .auth import may_read
from .errors import kb_problem
from .quick_queries import REMEMBERED_CHARS


class QueryFastPath:
    """ASGI middleware: GET ``/sparql`` with a query, answered directly; everything else passed on."""

    def __init__(self, app):
        self.app = app

    async def __call__(self, scope, receive, send):
        if scope["type"] == "http" and scope["method"] == "GET" and scope["path"] == "/sparql":
            response = await self._answer(Request(scope, receive))
            if response is not None:
                await response(scope, receive, send)
                return
        await self.app(scope, receive, send)

    @staticmethod
    async def _answer(request: Request):
        from .routers.sparql import _endpoint, run_query

        state = request.app.state
        if not may_read(state.tokens, request):
            return None   # the route answers 401 or 403
        parsed = _parsed(request.scope["query_string"], state.limits)
        if parsed is None:
            return None   # the service description, or a request the route refuses with its reason
        text, dataset = parsed
        try:
            return await run_query(state.kb, text, request.headers.get("accept", ""), dataset,
                                   _endpoint(request, "/sparql"), state.limits, state.query_threads,
                                   state.quick_queries, state.kept_answers)
        except KnowledgeBaseError as exc:
            return kb_problem(exc)


def _parsed(query_string: bytes, limits) -> tuple[str, Mapping[str, tuple[str, ...]]] | None:
    """The query and the dataset parameters of a GET's query string, or None when the route must answer."""
    if len(query_string) > REMEMBERED_CHARS:
        return _parse(query_string, limits)
    return _parse_remembered(query_string, limits)


def _parse(query_string: bytes, limits) -> tuple[str, Mapping[str, tuple[str, ...]]] | None:
    from .routers.sparql import _DATASET, _lists, _one

    # as Starlette reads them, without building its multi-dict
    params = parse_qsl(query_string.decode("latin-1"), keep_blank_values=True)
    if not any(k == "query" for k, _ in params):
        return None
    try:
        text = _one(params, "query", limits)
    except HTTPException:
        return None
    return text, MappingProxyType({k: tuple(v) for k, v in _lists(params, _DATASET).items()})


# a command post sends the same URLs again and again; what is kept cannot be changed by a request
_parse_remembered = functools.lru_cache(maxsize=256)(_parse)

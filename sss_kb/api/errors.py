"""One error format for every answer that is not a success: ``{"error": "<message>"}``.

HTTP errors the routes raise, requests FastAPI cannot validate (422) and the
knowledge base's refusals (400, its message naming the problem) all answer
with a :class:`Problem`. Each route lists the codes it may answer with
:func:`problems`, so that its OpenAPI entry names them.
"""

from __future__ import annotations

import logging

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import BaseModel, Field
from starlette.exceptions import HTTPException

from ..store import KnowledgeBaseError, StoreUnavailable

_log = logging.getLogger("sss.api")

_DESCRIPTIONS = {
    400: "Bad request: a malformed query, update or document, or a parameter out of range",
    413: "The request or the work it asks for is larger than the server's limit",
    401: "A token is needed: send 'Authorization: Bearer <token>'",
    403: "The token is wrong, or the server is read-only (started without a write token)",
    404: "No such graph in the store",
    406: "None of the media types the Accept header names is one this answer can take",
    415: "The request body's media type (or charset) is not one this endpoint reads",
    422: "A parameter that is not of its declared type",
    502: "The remote store the knowledge base lives in (sss serve --store) does not answer",
    503: "The query ran past the server's time limit and was stopped",
}


class Problem(BaseModel):
    """The body of every error answer."""

    error: str = Field(description="What is wrong, and what to do about it",
                       examples=["missing 'query' parameter"])


def problems(*codes: int) -> dict[int, dict]:
    """The ``responses=`` entries for the error codes a route may answer with.

    Examples
    --------
    >>> problems(400)[400]["model"].__name__
    'Problem'
    """
    return {code: {"model": Problem, "description": _DESCRIPTIONS[code]} for code in codes}


def problem(status: int, message: str, headers: dict | None = None) -> JSONResponse:
    """An error answer."""
    return JSONResponse({"error": message}, status_code=status, headers=headers)


async def _http_error(request: Request, exc: HTTPException) -> JSONResponse:
    headers = getattr(exc, "headers", None)
    if exc.status_code == 405:
        # Starlette names only the first route of the path; a client should learn every method it takes
        headers = {**(headers or {}), "Allow": ", ".join(_allowed_methods(request))}
    return problem(exc.status_code, str(exc.detail), headers)


def _allowed_methods(request: Request) -> list[str]:
    from starlette.routing import Match

    methods: set[str] = set()
    for route in request.app.routes:
        route_methods = getattr(route, "methods", None)
        if route_methods and route.matches(request.scope)[0] != Match.NONE:
            methods |= set(route_methods)
    return sorted(methods)


def _where(error: dict) -> str:
    return ".".join(str(p) for p in error.get("loc", ())) or "request"


async def _validation_error(request: Request, exc: RequestValidationError) -> JSONResponse:
    # e.g. "query.max_conflicts: Input should be a valid integer, unable to parse string as an integer"
    return problem(422, "; ".join(f"{_where(e)}: {e.get('msg', 'invalid')}" for e in exc.errors()))


def kb_problem(exc: KnowledgeBaseError) -> JSONResponse:
    """The answer to a knowledge base's refusal: 400 naming the problem, or 502 when its remote store does
    not answer."""
    return problem(502 if isinstance(exc, StoreUnavailable) else 400, str(exc))


async def _kb_error(request: Request, exc: KnowledgeBaseError) -> JSONResponse:
    return kb_problem(exc)


async def _internal_error(request: Request, exc: Exception) -> JSONResponse:
    # the traceback goes to the server's log, never to the client
    _log.error("%s %s failed", request.method, request.url.path, exc_info=exc)
    return problem(500, "internal server error; the server's log has the details")


def install_error_handlers(app: FastAPI) -> None:
    """Make every error of ``app`` answer as a :class:`Problem`, a bug's too (500, without its traceback)."""
    app.add_exception_handler(Exception, _internal_error)
    app.add_exception_handler(HTTPException, _http_error)
    app.add_exception_handler(RequestValidationError, _validation_error)
    app.add_exception_handler(KnowledgeBaseError, _kb_error)

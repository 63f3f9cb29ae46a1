"""What the routes receive through ``Depends``: the knowledge base, the request limits and the query threads,
from ``app.state``."""

from __future__ import annotations

from dataclasses import dataclass

from fastapi import Request

from ..store import KnowledgeBase


@dataclass(frozen=True)
class Limits:
    """The largest request the server takes.

    Parameters
    ----------
    max_body_bytes : int
        Largest request body, in bytes.
    max_query_chars : int
        Longest SPARQL query or update, in characters.
    max_upload_bytes : int
        Largest point cloud ``POST /ingest`` takes, in bytes.
    query_timeout_s : float
        Seconds a query may run while its answer is read.
    max_result_rows : int
        Most rows (or triples) a query may answer.
    """

    max_body_bytes: int
    max_query_chars: int
    max_upload_bytes: int = 4 * 1024**3
    query_timeout_s: float = 10.0
    max_result_rows: int = 1_000_000


async def get_kb(request: Request) -> KnowledgeBase:
    """The app's knowledge base."""
    return request.app.state.kb


async def get_limits(request: Request) -> Limits:
    """The app's request limits."""
    return request.app.state.limits


async def get_query_threads(request: Request):
    """The app's query threads (:class:`sss_kb.api.query_threads.QueryThreads`)."""
    return request.app.state.query_threads

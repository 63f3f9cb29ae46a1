"""The app factory: a knowledge base, the request limits, the error format and the routers, wired together."""

from __future__ import annotations

import os

from fastapi import Depends, FastAPI
from fastapi.middleware.cors import CORSMiddleware
from fastapi_offline import FastAPIOffline

from .. import __version__
from ..jobs import JobQueue
from ..store import KnowledgeBase
from .answers import KeptAnswers
from .auth import Tokens, require_read
from .deps import Limits
from .errors import install_error_handlers, problems
from .fast_query import QueryFastPath
from .query_threads import QueryThreads
from .quick_queries import QuickQueries
from .routers import OPEN_ROUTERS, ROUTERS

# a query to a remote store waits on the network, not on a core: as many threads as the clients a
# command post keeps busy (bench/server_load.py runs 16)
REMOTE_QUERY_THREADS = 16


def create_app(data_dir: str | os.PathLike | KnowledgeBase | None = None, *, max_body_bytes: int = 64 * 1024 * 1024,
               max_query_chars: int = 1_000_000, max_upload_bytes: int = 4 * 1024**3,
               query_timeout_s: float = 10.0, max_result_rows: int = 1_000_000,
               token: str | None = None, read_token: str | None = None,
               cors_origins: tuple[str, ...] = (), query_threads: int | None = None,
               inline_query_ms: float = 2.0, answer_cache_bytes: int = 64 * 1024 * 1024) -> FastAPI:
    """The FastAPI app over the knowledge base in ``data_dir``, with the current ontology loaded.

    Parameters
    ----------
    data_dir : str, path-like or KnowledgeBase, optional
        The knowledge base directory, or a knowledge base already open (on a remote store); in memory when
        None.
    max_body_bytes : int, optional
        Largest request body accepted, in bytes (larger ones get 413).
    max_query_chars : int, optional
        Longest SPARQL query or update accepted, in characters (longer ones get 413).
    max_upload_bytes : int, optional
        Largest point cloud ``POST /ingest`` takes, in bytes (written to disk as it comes).
    query_timeout_s : float, optional
        Seconds a query may run while its answer is read (then it is stopped: 503).
    max_result_rows : int, optional
        Most rows or triples a query may answer (more: 413).
    token : str, optional
        The bearer token writes need; without one the server is read-only (:mod:`sss_kb.api.auth`).
    read_token : str, optional
        The bearer token reads need (the write token reads too); reads are open without one.
    cors_origins : tuple of str, optional
        Origins whose pages may call the API from a browser; none by default.
    query_threads : int, optional
        Threads that run SPARQL queries (:mod:`sss_kb.api.query_threads`). By default the number of cores
        for the embedded store, whose queries keep a core busy, and :data:`REMOTE_QUERY_THREADS` for a
        remote one, whose queries wait on the network.
    inline_query_ms : float, optional
        A request seen to take at most this much CPU time on a query thread is answered on the event
        loop when it comes again on the same data (:mod:`sss_kb.api.quick_queries`); 0 turns that off.
    answer_cache_bytes : int, optional
        Most bytes of answers kept for the same request on the same data (:mod:`sss_kb.api.answers`);
        0 keeps none, and every request runs its query, even beside the same one running. Never used
        for a remote store.

    Returns
    -------
    app : fastapi.FastAPI
        Its knowledge base is ``app.state.kb``.

    Examples
    --------
    >>> from fastapi.testclient import TestClient
    >>> client = TestClient(create_app())
    >>> client.get("/health").json()["status"]
    'ok'
    >>> r = client.get("/sparql", params={"query": "SELECT * WHERE {"})
    >>> r.status_code, r.json()["error"].startswith("SPARQL syntax error")
    (400, True)
    """
    kb = data_dir if isinstance(data_dir, KnowledgeBase) else KnowledgeBase(data_dir)
    kb.ensure_ontology()
    # swagger-ui and redoc from the fastapi-offline package: the field has no network for a CDN
    app = FastAPIOffline(title="SSS knowledge base", version=__version__,
                         description="SPARQL 1.1 Protocol and REST access to the Semantic Support System for USAR.")
    app.state.kb = kb
    app.state.limits = Limits(max_body_bytes=max_body_bytes, max_query_chars=max_query_chars,
                              max_upload_bytes=max_upload_bytes, query_timeout_s=query_timeout_s,
                              max_result_rows=max_result_rows)
    app.state.jobs = JobQueue(kb)
    if query_threads is None:
        query_threads = REMOTE_QUERY_THREADS if kb.remote else max(2, os.cpu_count() or 2)
    app.state.query_threads = QueryThreads(threads=query_threads)
    app.state.quick_queries = QuickQueries(inline_ms=inline_query_ms)
    # off, none kept and none shared: every request is computed (bench/server_load.py measures both)
    app.state.kept_answers = KeptAnswers(max_bytes=answer_cache_bytes) if answer_cache_bytes else None
    app.state.tokens = Tokens(write=token or None, read=read_token or None)
    install_error_handlers(app)
    # any route may find a remote store gone (sss serve --store)
    for router in OPEN_ROUTERS:
        app.include_router(router, responses=problems(502))
    for router in ROUTERS:
        app.include_router(router, dependencies=[Depends(require_read)], responses=problems(502))
    from fastapi.staticfiles import StaticFiles

    from .routers.page import STATIC

    app.mount("/static", StaticFiles(directory=STATIC), name="static")   # the page's files: open, as the page
    if os.environ.get("SSS_QUERY_FAST_PATH", "1") != "0":
        app.add_middleware(QueryFastPath)   # inside the CORS middleware, added after it
    if cors_origins:
        app.add_middleware(CORSMiddleware, allow_origins=list(cors_origins), allow_methods=["GET", "POST"],
                           allow_headers=["Authorization", "Content-Type", "Accept"])
    return app

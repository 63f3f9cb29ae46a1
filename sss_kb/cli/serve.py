"""`sss serve`: the HTTP API on uvicorn."""

from __future__ import annotations

import os
import sys


def cmd_serve(args) -> int:
    from ..allocator import restart_with_jemalloc

    if getattr(args, "command_line", False):
        restart_with_jemalloc()   # before the store is opened; returns when there is nothing to do
    import uvicorn

    from ..api import create_app
    from .common import store_from_args

    app = create_app(store_from_args(args), max_body_bytes=args.max_body_mb * 1024 * 1024,
                     max_upload_bytes=args.max_upload_mb * 1024 * 1024, query_timeout_s=args.query_timeout,
                     max_result_rows=args.max_rows,
                     token=args.token or os.environ.get("SSS_TOKEN"),
                     read_token=args.read_token or os.environ.get("SSS_READ_TOKEN"),
                     cors_origins=tuple(args.cors_origin or ()), query_threads=args.query_threads,
                     inline_query_ms=args.inline_query_ms,
                     answer_cache_bytes=int(args.answer_cache_mb * 1024 * 1024))
    if app.state.tokens.write is None:
        print("sss serve: no write token (--token or SSS_TOKEN): the knowledge base is read-only over HTTP",
              file=sys.stderr)
    # an access log line is INFO: below that level uvicorn need not build one per request
    uvicorn.run(app, host=args.host, port=args.port, log_level=args.log_level,
                access_log=args.log_level.lower() in ("trace", "debug", "info"))
    return 0


def register(sub) -> None:
    s = sub.add_parser("serve", help="serve the SPARQL 1.1 Protocol and REST API over HTTP")
    s.add_argument("--host", default="127.0.0.1")
    s.add_argument("--port", type=int, default=8000)
    s.add_argument("--max-body-mb", type=int, default=64, help="largest request body accepted, in MiB")
    s.add_argument("--max-upload-mb", type=int, default=4096,
                   help="largest point cloud POST /ingest takes, in MiB (written to disk as it comes)")
    s.add_argument("--query-timeout", type=float, default=10.0, metavar="S",
                   help="seconds a query may run while its answer is read; then it is stopped (503)")
    s.add_argument("--max-rows", type=int, default=1_000_000, help="most rows or triples a query may answer (413)")
    s.add_argument("--query-threads", type=int, default=None, metavar="N",
                   help="threads that run SPARQL queries (default: the number of cores, or 16 with --store, "
                        "whose queries wait on the network)")
    s.add_argument("--inline-query-ms", type=float, default=2.0, metavar="MS",
                   help="a query seen to take at most this much CPU time on a thread runs on the event loop when it "
                        "comes again on the same data (default 2; 0 turns it off)")
    s.add_argument("--answer-cache-mb", type=float, default=64, metavar="MB",
                   help="most MiB of answers kept for the same query on the same data, until the next write "
                        "(default 64; 0 keeps none; never with --store)")
    s.add_argument("--log-level", default="info")
    s.add_argument("--token", help="bearer token that writes need (default $SSS_TOKEN; without one the server is "
                                   "read-only); prefer the variable, which other users cannot see in ps")
    s.add_argument("--read-token", help="bearer token that reads need too (default $SSS_READ_TOKEN; reads are "
                                        "open without one)")
    s.add_argument("--cors-origin", action="append", metavar="ORIGIN",
                   help="an origin whose web pages may call the API (repeat for more; none by default)")
    s.set_defaults(func=cmd_serve)

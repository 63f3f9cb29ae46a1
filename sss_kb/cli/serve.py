"""`sss serve`: the HTTP API on uvicorn."""

from __future__ import annotations


def cmd_serve(args) -> int:
    import uvicorn

    from ..api import create_app
    from ..store import data_dir_from_env

    app = create_app(data_dir_from_env(args.data), max_body_bytes=args.max_body_mb * 1024 * 1024)
    uvicorn.run(app, host=args.host, port=args.port, log_level=args.log_level)
    return 0


def register(sub) -> None:
    s = sub.add_parser("serve", help="serve the SPARQL 1.1 Protocol and REST API over HTTP")
    s.add_argument("--host", default="127.0.0.1")
    s.add_argument("--port", type=int, default=8000)
    s.add_argument("--max-body-mb", type=int, default=64, help="largest request body accepted, in MiB")
    s.add_argument("--log-level", default="info")
    s.set_defaults(func=cmd_serve)

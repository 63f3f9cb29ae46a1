"""`sss query` and `sss update`: SPARQL 1.1 on the knowledge base."""

from __future__ import annotations

import sys

from ..formats import results_names
from .common import open_kb, read_sparql


def cmd_query(args) -> int:
    from ..results import serialize_result
    from ..vocab import SPARQL_PREFIXES

    sparql = read_sparql(args)
    if args.prefixes:
        sparql = SPARQL_PREFIXES + sparql
    with open_kb(args) as kb:
        text = serialize_result(kb.query(sparql, union=not args.default_graph_only), args.format)
    sys.stdout.write(text if text.endswith("\n") else text + "\n")
    return 0


def cmd_update(args) -> int:
    from ..vocab import SPARQL_PREFIXES

    sparql = read_sparql(args)
    with open_kb(args) as kb:
        before = len(kb)
        kb.update(SPARQL_PREFIXES + sparql if args.prefixes else sparql)
        print(f"update applied: {len(kb) - before:+d} quads")
    return 0


def register(sub) -> None:
    for name, func, helptext in (("query", cmd_query, "run a SPARQL 1.1 query on Oxigraph"),
                                 ("update", cmd_update, "run a SPARQL 1.1 Update (one transaction)")):
        q = sub.add_parser(name, help=helptext)
        q.add_argument("sparql", nargs="?", metavar="SPARQL", help="the request, or '-' to read standard input")
        q.add_argument("--file", metavar="PATH", help="read the request from a file")
        q.add_argument("--prefixes", action="store_true",
                       help="prepend the sss:, geo:, sosa:, prov:, rdfs: ... prefixes")
        if name == "query":
            q.add_argument("--format", default="json", choices=results_names(),
                           help="result format (default: SPARQL 1.1 JSON results)")
            q.add_argument("--default-graph-only", action="store_true",
                           help="query the default graph alone instead of the union of all graphs")
        q.set_defaults(func=func)

"""The `sss` entry point: the parser from every command group, and errors as one line on standard error."""

from __future__ import annotations

import argparse
import sys

from .. import __version__
from . import demo, extract, figures, gis, ingest, kb, ontology, plan, query, rcc8, rules, serve, simulate, space

# The order of `sss --help`.
GROUPS = (ontology, kb, ingest, gis, rules, query, plan, space, simulate, figures, demo, extract, rcc8, serve)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="sss", description="Semantic Support System for USAR: a semantic model of a "
                                "disaster area in an OWL knowledge base, from robots' laser scans.")
    p.add_argument("--version", action="version", version=f"sss {__version__}")
    p.add_argument("--data", metavar="DIR", help="knowledge base directory (default: $SSS_DATA or ./sss-data)")
    p.add_argument("--store", metavar="URL", help="keep the knowledge base in a remote SPARQL 1.1 store instead, "
                   "e.g. http://127.0.0.1:7878 for `oxigraph serve` (default: $SSS_STORE)")
    # stores other than Oxigraph's server name their endpoints otherwise (README, "A managed store")
    p.add_argument("--store-query", metavar="URL", help="the store's SPARQL query endpoint (default: URL/query)")
    p.add_argument("--store-update", metavar="URL", help="the store's SPARQL update endpoint (default: URL/update)")
    p.add_argument("--store-data", metavar="URL",
                   help="the store's Graph Store Protocol endpoint, which takes TriG (default: URL/store)")
    p.add_argument("--store-union", choices=("oxigraph", "graphs"), default="oxigraph",
                   help="how a query reads every graph: Oxigraph's union-default-graph parameter, or the "
                        "named graphs listed in each request, for any store (default: oxigraph)")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for group in GROUPS:
        group.register(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    args.command_line = argv is None   # this process is the command: it may start itself again (sss serve)

    from extractors.pointcloud import PointCloudError

    from ..ontology import OntologyError, ReasonerError
    from ..store import KnowledgeBaseError

    try:
        return args.func(args)
    except (KnowledgeBaseError, OntologyError, ReasonerError, PointCloudError, ValueError) as exc:
        print(f"sss: error: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # output piped into `head` and the like
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())

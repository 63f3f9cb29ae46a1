"""What several command groups share: opening the knowledge base, reading a SPARQL request."""

from __future__ import annotations

import sys
from pathlib import Path


def open_kb(args, *, ontology: bool = True):
    """The knowledge base in ``--store`` or ``--data`` (or ``$SSS_STORE``, ``$SSS_DATA``), with the current
    ontology loaded."""
    kb = store_from_args(args)
    if ontology:
        kb.ensure_ontology()
    return kb


def store_from_args(args):
    """The knowledge base in ``--store`` (with its ``--store-*`` endpoints) or ``--data``, as it is."""
    from ..store import open_knowledge_base

    return open_knowledge_base(args.data, args.store, query_endpoint=args.store_query,
                               update_endpoint=args.store_update, store_endpoint=args.store_data,
                               union=args.store_union)


def read_sparql(args) -> str:
    """The request from ``--file``, from standard input (``-``) or from the argument itself."""
    if args.file:
        return Path(args.file).read_text(encoding="utf-8")
    if args.sparql == "-":
        return sys.stdin.read()
    if not args.sparql:
        raise SystemExit("sss: give a SPARQL string, '-' for standard input, or --file")
    return args.sparql

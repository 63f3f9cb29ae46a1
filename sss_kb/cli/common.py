"""What several command groups share: opening the knowledge base, reading a SPARQL request."""

from __future__ import annotations

import sys
from pathlib import Path


def open_kb(args, *, ontology: bool = True):
    """The knowledge base in ``--store`` or ``--data`` (or ``$SSS_STORE``, ``$SSS_DATA``), with the current
    ontology loaded."""
    from ..store import open_knowledge_base

    kb = open_knowledge_base(args.data, args.store)
    if ontology:
        kb.ensure_ontology()
    return kb


def read_sparql(args) -> str:
    """The request from ``--file``, from standard input (``-``) or from the argument itself."""
    if args.file:
        return Path(args.file).read_text(encoding="utf-8")
    if args.sparql == "-":
        return sys.stdin.read()
    if not args.sparql:
        raise SystemExit("sss: give a SPARQL string, '-' for standard input, or --file")
    return args.sparql

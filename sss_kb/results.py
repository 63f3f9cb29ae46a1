"""SPARQL results as SPARQL 1.1 JSON, CSV or a text table."""

from __future__ import annotations

import pyoxigraph as ox

from .vocab import PREFIXES

FORMATS = ("json", "csv", "tsv", "xml", "table")


def shorten(term) -> str:
    """A term as a person reads it: prefixed names for IRIs, plain values for literals."""
    if term is None:
        return ""
    if isinstance(term, ox.NamedNode):
        iri = term.value
        for prefix, ns in sorted(PREFIXES.items(), key=lambda kv: -len(kv[1])):
            if iri.startswith(ns) and len(iri) > len(ns):
                return f"{prefix}:{iri[len(ns):]}"
        return f"<{iri}>"
    if isinstance(term, ox.BlankNode):
        return f"_:{term.value}"
    if isinstance(term, ox.Literal):
        return term.value
    return str(term)


def table(variables: list[str], rows: list[list]) -> str:
    cells = [[shorten(v) for v in row] for row in rows]
    widths = [max([len(h)] + [len(r[k]) for r in cells]) for k, h in enumerate(variables)]
    line = "  ".join(h.ljust(w) for h, w in zip(variables, widths, strict=True)).rstrip()
    out = [line, "  ".join("-" * w for w in widths)]
    out += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in cells]
    return "\n".join(out)


def solutions_rows(result) -> tuple[list[str], list[list]]:
    variables = [v.value for v in result.variables]
    rows = [[sol[v] for v in variables] for sol in result]
    return variables, rows


def serialize_result(result, fmt: str = "json") -> str:
    """Serialise the result of :meth:`KnowledgeBase.query` in one of :data:`FORMATS`."""
    fmt = fmt.lower()
    if fmt not in FORMATS:
        raise ValueError(f"unknown result format {fmt!r}; use one of {', '.join(FORMATS)}")
    if isinstance(result, ox.QueryTriples):
        if fmt == "table":
            triples = list(result)
            return table(["subject", "predicate", "object"], [[t.subject, t.predicate, t.object] for t in triples])
        return ox.serialize(list(result), format=ox.RdfFormat.TURTLE, prefixes=dict(PREFIXES)).decode("utf-8")
    if isinstance(result, ox.QueryBoolean):
        if fmt == "table":
            return "true" if bool(result) else "false"
    if fmt == "table":
        return table(*solutions_rows(result))
    qformat = {"json": ox.QueryResultsFormat.JSON, "csv": ox.QueryResultsFormat.CSV,
               "tsv": ox.QueryResultsFormat.TSV, "xml": ox.QueryResultsFormat.XML}[fmt]
    return result.serialize(format=qformat).decode("utf-8")

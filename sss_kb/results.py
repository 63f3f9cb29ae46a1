"""SPARQL results as a person or another program reads them: SPARQL 1.1 JSON, CSV, TSV, XML or a text table."""

from __future__ import annotations

import pyoxigraph as ox

from .formats import rdf_format, results_format, results_names
from .store.remote import GraphResult
from .vocab import PREFIXES

FORMATS = tuple(results_names())


def shorten(term) -> str:
    """A term as a person reads it: prefixed names for IRIs, plain values for literals.

    Parameters
    ----------
    term : pyoxigraph term or None
        An IRI, blank node or literal; None (an unbound variable) gives an empty string.

    Returns
    -------
    text : str

    Examples
    --------
    >>> shorten(ox.NamedNode("https://w3id.org/sss/ontology#Building"))
    'sss:Building'
    >>> shorten(ox.NamedNode("https://example.org/x")), shorten(ox.Literal("3"))
    ('<https://example.org/x>', '3')
    """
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


def shorten_iri(iri: str) -> str:
    """An IRI given as a string, shortened as :func:`shorten` does.

    Examples
    --------
    >>> shorten_iri("https://w3id.org/sss/data/building-1")
    'data:building-1'
    """
    return shorten(ox.NamedNode(iri))


def table(variables: list[str], rows: list[list]) -> str:
    """A text table: a header of variable names, a rule, then one line per row of shortened terms.

    Parameters
    ----------
    variables : list of str
        The column headers.
    rows : list of lists of terms
        The cells, one list per row (see :func:`shorten`).

    Returns
    -------
    text : str
        Columns are left-aligned, two spaces apart; trailing spaces are cut.

    Examples
    --------
    >>> print(table(["b", "n"], [[ox.NamedNode("https://w3id.org/sss/data/b1"), ox.Literal("2")]]))
    b        n
    -------  -
    data:b1  2
    """
    cells = [[shorten(v) for v in row] for row in rows]
    widths = [max([len(h)] + [len(r[k]) for r in cells]) for k, h in enumerate(variables)]
    line = "  ".join(h.ljust(w) for h, w in zip(variables, widths, strict=True)).rstrip()
    out = [line, "  ".join("-" * w for w in widths)]
    out += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in cells]
    return "\n".join(out)


def solutions_rows(result) -> tuple[list[str], list[list]]:
    """The variable names and the rows of terms of a SELECT result (read it once)."""
    variables = [v.value for v in result.variables]
    rows = [[sol[v] for v in variables] for sol in result]
    return variables, rows


def is_graph(result) -> bool:
    """Whether a query's result is a graph (CONSTRUCT, DESCRIBE), from the embedded store or a remote one."""
    return isinstance(result, (ox.QueryTriples, GraphResult))


def serialize_result(result, fmt: str = "json") -> str:
    """Serialise the result of :meth:`KnowledgeBase.query` in one of :data:`FORMATS`.

    Parameters
    ----------
    result : pyoxigraph.QuerySolutions, QueryBoolean or QueryTriples
        The query's result, read in the thread that ran the query.
    fmt : str, optional
        A results format name of :mod:`sss_kb.formats` (json, csv, tsv, xml, table). CONSTRUCT and
        DESCRIBE results are written as Turtle, or as a subject-predicate-object table.

    Returns
    -------
    text : str

    Examples
    --------
    >>> from sss_kb.store import KnowledgeBase
    >>> print(serialize_result(KnowledgeBase().query("SELECT ?x WHERE { VALUES ?x { 1 2 } }"), "csv"))
    x
    1
    2
    <BLANKLINE>
    """
    fmt = fmt.lower()
    if fmt not in FORMATS:
        raise ValueError(f"unknown result format {fmt!r}; use one of {', '.join(FORMATS)}")
    if is_graph(result):
        if fmt == "table":
            triples = list(result)
            return table(["subject", "predicate", "object"], [[t.subject, t.predicate, t.object] for t in triples])
        return ox.serialize(list(result), format=rdf_format("ttl").oxigraph, prefixes=dict(PREFIXES)).decode("utf-8")
    if isinstance(result, ox.QueryBoolean):
        if fmt == "table":
            return "true" if bool(result) else "false"
    if fmt == "table":
        return table(*solutions_rows(result))
    return result.serialize(format=results_format(fmt).oxigraph).decode("utf-8")


_XSD_STRING = "http://www.w3.org/2001/XMLSchema#string"


def json_term(term) -> dict:
    """A term as SPARQL 1.1 Query Results JSON writes it.

    >>> json_term(ox.Literal("3", datatype=ox.NamedNode("http://www.w3.org/2001/XMLSchema#integer")))
    {'type': 'literal', 'value': '3', 'datatype': 'http://www.w3.org/2001/XMLSchema#integer'}
    >>> json_term(ox.Literal("Trümmer", language="de"))
    {'type': 'literal', 'value': 'Trümmer', 'xml:lang': 'de'}
    """
    if isinstance(term, ox.NamedNode):
        return {"type": "uri", "value": term.value}
    if isinstance(term, ox.BlankNode):
        return {"type": "bnode", "value": term.value}
    if isinstance(term, ox.Literal):
        out = {"type": "literal", "value": term.value}
        if term.language:
            out["xml:lang"] = term.language
        elif term.datatype.value != _XSD_STRING:
            out["datatype"] = term.datatype.value
        return out
    return {"type": "triple", "value": {"subject": json_term(term.subject), "predicate": json_term(term.predicate),
                                        "object": json_term(term.object)}}


def solutions_json(variables: list[str], rows: list[list]) -> bytes:
    """SELECT results (variable names and rows of terms, None for unbound) as SPARQL 1.1 Query Results JSON.

    >>> solutions_json(["b"], [[ox.NamedNode("urn:b1")], [None]])
    b'{"head":{"vars":["b"]},"results":{"bindings":[{"b":{"type":"uri","value":"urn:b1"}},{}]}}'
    """
    import json

    bindings = [{v: json_term(t) for v, t in zip(variables, row, strict=True) if t is not None} for row in rows]
    # compact, as Oxigraph's own writer is (sss_kb.api.quick_queries hands it some of the same answers)
    return json.dumps({"head": {"vars": variables}, "results": {"bindings": bindings}},
                      ensure_ascii=False, separators=(",", ":")).encode("utf-8")

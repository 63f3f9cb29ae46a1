"""SPARQL requests read as text: their operations, dataset clauses and the graphs they name.

Oxigraph runs a query over a dataset given beside it, but an update only over the dataset its
text names (``USING``, ``USING NAMED``, ``WITH``). The SPARQL 1.1 Protocol gives an update's
dataset as parameters (``using-graph-uri``, ``using-named-graph-uri``), and the knowledge base
reads an update's WHERE over the same union of graphs its queries see. Both are written into the
update's text here: the ``USING`` clauses go before the WHERE of each operation that has one.

The lexer knows SPARQL's tokens only as far as that needs: IRIs, strings, comments and prefixed
names are skipped whole, so a keyword inside them is never taken for one, and braces give the
nesting.

Examples
--------
>>> with_dataset("INSERT { ?s a <urn:T> } WHERE { ?s a <urn:S> }", ["urn:g"], [])
'INSERT { ?s a <urn:T> } USING <urn:g> WHERE { ?s a <urn:S> }'
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass, field

_TOKEN = re.compile(r"""
    (?P<space>\s+)
  | (?P<comment>\#[^\n]*)
  | (?P<string>\"\"\"(?:[^"\\]|\\.|"(?!""))*\"\"\"
              | '''(?:[^'\\]|\\.|'(?!''))*'''
              | "(?:[^"\\\n]|\\.)*" | '(?:[^'\\\n]|\\.)*')
  | (?P<iri><[^<>"{}|^`\\\x00-\x20]*>)
  | (?P<var>[?$][A-Za-z0-9_\u00b7-\U0010ffff]+)
  | (?P<name>[A-Za-z_0-9\u00b7-\U0010ffff][A-Za-z_0-9\u00b7-\U0010ffff.\-]*(?::[^\s{}()\[\];,"'<>]*)?
            | :[^\s{}()\[\];,"'<>]*)
  | (?P<punct>.)
""", re.VERBOSE | re.DOTALL)

# the first keyword of each SPARQL 1.1 Update operation
_OPERATIONS = {"LOAD", "CLEAR", "DROP", "CREATE", "ADD", "MOVE", "COPY", "INSERT", "DELETE", "WITH"}


class SparqlTextError(ValueError):
    """A request whose structure (quotes, braces) is broken, or whose dataset clauses conflict."""


@dataclass(frozen=True)
class Token:
    kind: str      # "string", "iri", "var", "name", "punct"
    text: str
    start: int
    end: int
    depth: int     # braces open before it

    @property
    def keyword(self) -> str:
        """The token upper-cased when it is a bare word (a possible keyword), else ''."""
        return self.text.upper() if self.kind == "name" and self.text.isalpha() else ""


@functools.lru_cache(maxsize=512)   # a command post sends the same questions again and again
def tokens(text: str) -> tuple[Token, ...]:
    """The tokens of a SPARQL request, without spaces and comments, each with its brace depth.

    Raises
    ------
    SparqlTextError
        An unterminated string or IRI, or braces that do not match.

    Examples
    --------
    >>> [(t.text, t.depth) for t in tokens('ASK { ?s <urn:p> "}" # }\\n }')]
    [('ASK', 0), ('{', 0), ('?s', 1), ('<urn:p>', 1), ('"}"', 1), ('}', 0)]
    """
    out, depth = [], 0
    for m in _TOKEN.finditer(text):
        kind = m.lastgroup
        if kind in ("space", "comment"):
            continue
        value = m.group()
        if kind == "punct":
            if value in "\"'":
                raise SparqlTextError(f"unterminated string at character {m.start()}")
            if value == "}":
                depth -= 1
                if depth < 0:
                    raise SparqlTextError(f"'}}' without its '{{' at character {m.start()}")
        out.append(Token(kind, value, m.start(), m.end(), depth))
        if value == "{" and kind == "punct":
            depth += 1
    if depth:
        raise SparqlTextError("a '{' is never closed")
    return tuple(out)


@dataclass
class Operation:
    """One operation of an update request: its tokens, from its first keyword to its end."""

    tokens: list[Token]
    kind: str = ""                  # INSERT DATA, DELETE DATA, DELETE WHERE, MODIFY, LOAD, CLEAR, ...
    where: Token | None = None      # the WHERE keyword of a MODIFY or DELETE WHERE
    dataset: list[str] = field(default_factory=list)   # its USING / WITH keywords

    @property
    def start(self) -> int:
        return self.tokens[0].start


def operations(update: str) -> list[Operation]:
    """The operations of a SPARQL 1.1 Update request, in order.

    Examples
    --------
    >>> [(op.kind, op.dataset) for op in operations(
    ...     "PREFIX : <urn:> CLEAR ALL ; WITH :g DELETE { ?s ?p ?o } WHERE { ?s ?p ?o } ; DELETE WHERE { ?s ?p 1 }")]
    [('CLEAR', []), ('MODIFY', ['WITH']), ('DELETE WHERE', [])]
    """
    ops: list[Operation] = []
    current: Operation | None = None
    pending_prologue = False
    for tok in tokens(update):
        kw = tok.keyword if tok.depth == 0 else ""
        if tok.depth == 0 and tok.text == ";" and tok.kind == "punct":
            current, pending_prologue = None, False
            continue
        if kw in ("PREFIX", "BASE") and current is None:
            pending_prologue = True
            continue
        if current is None:
            if kw in _OPERATIONS:
                current = Operation([tok])
                ops.append(current)
            elif not pending_prologue:
                raise SparqlTextError(f"expected an update operation at character {tok.start}, not {tok.text!r}")
            continue
        current.tokens.append(tok)
    for op in ops:
        _classify(op)
    return ops


def _classify(op: Operation) -> None:
    words = [t.keyword for t in op.tokens if t.depth == 0]
    first = words[0]
    second = words[1] if len(words) > 1 else ""
    if first in ("INSERT", "DELETE") and second == "DATA":
        op.kind = f"{first} DATA"
    elif first == "DELETE" and second == "WHERE":
        op.kind = "DELETE WHERE"
        op.where = next(t for t in op.tokens if t.depth == 0 and t.keyword == "WHERE")
    elif first in ("INSERT", "DELETE", "WITH"):
        op.kind = "MODIFY"
        op.dataset = [w for w in words if w in ("USING", "WITH")]
        op.where = next((t for t in op.tokens if t.depth == 0 and t.keyword == "WHERE"), None)
        if op.where is None:
            raise SparqlTextError(f"the {first} operation at character {op.start} has no WHERE clause")
    else:
        op.kind = first


@functools.lru_cache(maxsize=512)
def names_dataset(query: str) -> bool:
    """Whether a query names its own dataset (FROM or FROM NAMED); False for text too broken to tell,
    which the engine then reports.

    >>> names_dataset("SELECT * FROM <urn:g> { ?s ?p ?o }"), names_dataset("SELECT * { ?s <urn:from> ?o }")
    (True, False)
    """
    try:
        return any(t.keyword == "FROM" for t in tokens(query) if t.depth == 0)
    except SparqlTextError:
        return False


@functools.lru_cache(maxsize=512)
def solution_limit(query: str) -> int | None:
    """The LIMIT on a query's own solutions (a subquery's aside): the most rows a SELECT can answer; None
    when it has none, or for text too broken to tell.

    >>> solution_limit("SELECT ?b { { SELECT ?b { ?b ?p ?o } LIMIT 5000 } } ORDER BY ?b LIMIT 20 OFFSET 5")
    20
    >>> solution_limit("SELECT ?b { ?b <urn:limit> 3 }") is None
    True
    """
    try:
        toks = tokens(query)
    except SparqlTextError:
        return None
    for t, after in zip(toks, toks[1:], strict=False):
        if t.depth == 0 and t.keyword == "LIMIT" and after.kind == "name" and after.text.isdigit():
            return int(after.text)
    return None


def with_dataset(update: str, default: list[str], named: list[str]) -> str:
    """The update with each WHERE read over the dataset ``default`` and ``named`` (graph IRIs), as the
    protocol's ``using-graph-uri`` and ``using-named-graph-uri`` give it.

    Each operation with a WHERE gets ``USING <g>`` for each of ``default`` and ``USING NAMED <g>`` for
    each of ``named`` before its WHERE; ``DELETE WHERE { P }`` becomes ``DELETE { P } USING ... WHERE
    { P }``, which is what it stands for. Operations without a WHERE are left as they are. As in a
    USING clause, a dataset with default graphs only has no named graphs, and the other way round.

    Raises
    ------
    SparqlTextError
        The update names its own dataset as well (USING or WITH: the protocol's 400), or its text is
        broken.

    Examples
    --------
    >>> print(with_dataset("DELETE WHERE { ?s <urn:p> ?o }", ["urn:a"], ["urn:b"]))
    DELETE { ?s <urn:p> ?o } USING <urn:a> USING NAMED <urn:b> WHERE { ?s <urn:p> ?o }
    """
    clause = "".join(f"USING <{g}> " for g in default) + "".join(f"USING NAMED <{g}> " for g in named)
    return rewrite_where(update, clause) if clause else update


def rewrite_where(update: str, clause: str, *, keep_own: bool = False, before: str = "") -> str:
    """The update with ``clause`` (USING clauses) before the WHERE of each operation that has one, and
    ``before`` (whole operations, each ending in ";") ahead of each such operation.

    Parameters
    ----------
    keep_own : bool, optional
        Leave an operation that names its own dataset as it is; else such an operation raises.

    Raises
    ------
    SparqlTextError
        An operation that names its own dataset (when not ``keep_own``), or broken text.
    """
    out, at = [], 0
    for op in operations(update):
        if op.where is None:
            continue
        if op.dataset:
            if keep_own:
                continue
            raise SparqlTextError(f"the update names its own dataset ({', '.join(op.dataset)}) as well as "
                                  "using-graph-uri / using-named-graph-uri: give one or the other")
        out += [update[at:op.start], before]
        at = op.start
        if op.kind == "DELETE WHERE":
            p0, p1 = _block_after(op, op.where)
            pattern = update[p0:p1]
            out += [update[at:op.tokens[0].end], f" {pattern} {clause}WHERE {pattern}"]
            at = p1
        else:
            out += [update[at:op.where.start], clause]
            at = op.where.start
    out.append(update[at:])
    return "".join(out)


def _block_after(op: Operation, keyword: Token) -> tuple[int, int]:
    """The character span of the brace block that follows ``keyword`` in the operation."""
    toks = op.tokens
    i = toks.index(keyword) + 1
    if i >= len(toks) or toks[i].text != "{":
        raise SparqlTextError(f"expected '{{' after {keyword.text} at character {keyword.end}")
    depth = toks[i].depth
    for t in toks[i + 1:]:
        if t.text == "}" and t.kind == "punct" and t.depth == depth:
            return toks[i].start, t.end
    raise SparqlTextError("a '{' is never closed")


def named_graph_iris(update: str) -> set[str]:
    """The graph IRIs an update names after GRAPH, INTO, TO or USING, written as full IRIs or with a
    prefix it declares (relative IRIs are left out).

    Examples
    --------
    >>> sorted(named_graph_iris("PREFIX ex: <urn:x:> INSERT DATA { GRAPH ex:g { <urn:s> <urn:p> 1 } } ;"
    ...                         " ADD <urn:a> TO <urn:b>"))
    ['urn:b', 'urn:x:g']
    """
    toks = tokens(update)
    prefixes: dict[str, str] = {}
    found: set[str] = set()
    for i, t in enumerate(toks[:-1]):
        nxt = toks[i + 1]
        if t.keyword == "PREFIX" and i + 2 < len(toks) and toks[i + 2].kind == "iri":
            prefixes[nxt.text.rstrip(":")] = toks[i + 2].text[1:-1]
        elif t.keyword in ("GRAPH", "INTO", "TO", "USING", "NAMED"):
            if nxt.kind == "iri" and ":" in nxt.text:
                found.add(nxt.text[1:-1])
            elif nxt.kind == "name" and ":" in nxt.text:
                prefix, local = nxt.text.split(":", 1)
                if prefix in prefixes:
                    found.add(prefixes[prefix] + local)
    return found


_FETCHING = re.compile(r"\b(SERVICE|LOAD)\b", re.IGNORECASE)


@functools.lru_cache(maxsize=512)
def fetching_keyword(text: str) -> str | None:
    """The keyword by which a query or update would make the server fetch a URL it is given: SERVICE (a
    federated query) or LOAD (an update that reads a document from the web); None when there is none.

    Text too broken to lex is judged by the words alone, so that nothing the engine might still read
    slips through.

    Examples
    --------
    >>> fetching_keyword("SELECT * { SERVICE <http://127.0.0.1:9/x> { ?s ?p ?o } }")
    'SERVICE'
    >>> fetching_keyword("LOAD <http://example.org/a.ttl>"), fetching_keyword('ASK { ?s ?p "LOAD" }')
    ('LOAD', None)
    """
    try:
        toks = tokens(text)
    except SparqlTextError:
        found = _FETCHING.search(text)
        return found.group(1).upper() if found else None
    for t in toks:
        if t.keyword == "SERVICE" or (t.keyword == "LOAD" and t.depth == 0):
            return t.keyword
    return None

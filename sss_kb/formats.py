"""One registry of the RDF formats and SPARQL result formats that SSS reads and writes.

Each format is registered once, the way rdflib's ``plugin.register`` names
its parsers and serialisers, with everything the store, the HTTP API and the
command line need to know about it: the names a user may give, the file
suffixes it is guessed from, its media types (the first is the one SSS
answers with), and what pyoxigraph and rdflib call it.

The order of registration is the order in which lists of formats are shown
(``sss export --format``, error messages).

Examples
--------
>>> rdf_format("turtle").name, rdf_format("turtle").media_type
('ttl', 'text/turtle')
>>> rdf_format_for_suffix(".owl").rdflib
'xml'
>>> [f.name for f in rdf_formats(exportable=True)]
['ttl', 'owl', 'jsonld', 'nt', 'nq', 'trig']
>>> results_format_for_media_type("application/json").name
'json'
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import pyoxigraph as ox

# The bodies of the SPARQL 1.1 Protocol's requests (a query, an update), beside the HTML form's encoding.
SPARQL_QUERY_TYPE = "application/sparql-query"
SPARQL_UPDATE_TYPE = "application/sparql-update"
FORM_TYPE = "application/x-www-form-urlencoded"


class UnknownFormatError(ValueError):
    """A format name, suffix or media type that no registered format has."""


@dataclass(frozen=True)
class RdfFormat:
    """An RDF serialisation, with its names, suffixes, media types and its names in pyoxigraph and rdflib.

    Parameters
    ----------
    name : str
        The short name SSS shows (``ttl``).
    aliases : tuple of str
        Other names accepted for it (``turtle``).
    suffixes : tuple of str
        File suffixes, with the dot, that name this format.
    media_types : tuple of str
        Its media types; the first is the one SSS answers with.
    oxigraph : pyoxigraph.RdfFormat
        The format in pyoxigraph's parser and serialiser.
    rdflib : str
        The format's name for rdflib's ``Graph.parse`` and ``Graph.serialize``.
    quads : bool
        The format holds named graphs (N-Quads, TriG).
    prefixes : bool
        Its serialiser writes prefixed names, so SSS hands it the prefixes of :mod:`sss_kb.vocab`.
    exportable : bool
        Offered by ``sss export``, ``GET /export`` and content negotiation.
    """

    name: str
    aliases: tuple[str, ...]
    suffixes: tuple[str, ...]
    media_types: tuple[str, ...]
    oxigraph: ox.RdfFormat
    rdflib: str
    quads: bool = False
    prefixes: bool = False
    exportable: bool = True

    @property
    def names(self) -> tuple[str, ...]:
        """The name, then the aliases."""
        return (self.name, *self.aliases)

    @property
    def media_type(self) -> str:
        """The media type SSS answers with."""
        return self.media_types[0]


@dataclass(frozen=True)
class ResultsFormat:
    """A serialisation of SPARQL SELECT and ASK results.

    Parameters
    ----------
    name : str
        The name ``sss query --format`` takes.
    media_types : tuple of str
        Media types a client may ask for; the first is the one SSS answers with.
        Empty for a format read by people only (the text table).
    oxigraph : pyoxigraph.QueryResultsFormat or None
        The format in pyoxigraph; None when SSS writes it itself.
    """

    name: str
    media_types: tuple[str, ...]
    oxigraph: ox.QueryResultsFormat | None

    @property
    def media_type(self) -> str | None:
        """The media type SSS answers with (None for the text table)."""
        return self.media_types[0] if self.media_types else None


_RDF: dict[str, RdfFormat] = {}
_RESULTS: dict[str, ResultsFormat] = {}


def register_rdf(fmt: RdfFormat) -> RdfFormat:
    """Add an RDF format to the registry; its names must be new.

    Parameters
    ----------
    fmt : RdfFormat
        The format to add.

    Returns
    -------
    fmt : RdfFormat
        The format, as registered.
    """
    taken = [n for n in fmt.names if n in _RDF]
    if taken:
        raise ValueError(f"RDF format names already registered: {', '.join(taken)}")
    for n in fmt.names:
        _RDF[n] = fmt
    return fmt


def register_results(fmt: ResultsFormat) -> ResultsFormat:
    """Add a SPARQL results format to the registry; its name must be new."""
    if fmt.name in _RESULTS:
        raise ValueError(f"results format {fmt.name!r} is already registered")
    _RESULTS[fmt.name] = fmt
    return fmt


def rdf_formats(*, exportable: bool | None = None, quads: bool | None = None) -> list[RdfFormat]:
    """The registered RDF formats in registration order, optionally only those with the given properties.

    Parameters
    ----------
    exportable : bool, optional
        Keep only the formats that are (True) or are not (False) offered for export.
    quads : bool, optional
        Keep only the formats that hold (True) or do not hold (False) named graphs.

    Returns
    -------
    formats : list of RdfFormat

    Examples
    --------
    >>> [f.name for f in rdf_formats(quads=True)]
    ['nq', 'trig']
    """
    out = list(dict.fromkeys(_RDF.values()))
    if exportable is not None:
        out = [f for f in out if f.exportable == exportable]
    if quads is not None:
        out = [f for f in out if f.quads == quads]
    return out


def rdf_names() -> list[str]:
    """Every name and alias of a registered RDF format, sorted (for messages listing the choices).

    Examples
    --------
    >>> rdf_names()[:3]
    ['json-ld', 'jsonld', 'n3']
    """
    return sorted(_RDF)


def is_rdf_name(name: str) -> bool:
    """Whether ``name`` (in any case) names a registered RDF format."""
    return name.lower() in _RDF


def rdf_format(name: str) -> RdfFormat:
    """The RDF format called ``name`` or one of its aliases, in any case.

    Parameters
    ----------
    name : str
        A format name such as ``ttl``, ``turtle``, ``owl`` or ``json-ld``.

    Returns
    -------
    fmt : RdfFormat

    Raises
    ------
    UnknownFormatError
        When no format has that name; the message lists the names.

    Examples
    --------
    >>> rdf_format("RDF").oxigraph
    <RdfFormat RDF/XML>
    """
    try:
        return _RDF[name.lower()]
    except KeyError:
        raise UnknownFormatError(f"unknown RDF format {name!r}; use one of {', '.join(rdf_names())}") from None


def rdf_format_for_suffix(suffix: str) -> RdfFormat | None:
    """The RDF format a file suffix (``.ttl``, in any case) names, or None.

    Examples
    --------
    >>> rdf_format_for_suffix(".JSON").name
    'jsonld'
    >>> rdf_format_for_suffix(".csv") is None
    True
    """
    suffix = suffix.lower()
    return next((f for f in rdf_formats() if suffix in f.suffixes), None)


def rdf_format_for_media_type(media_type: str) -> RdfFormat | None:
    """The RDF format with this media type (parameters such as ``charset`` ignored), or None.

    Examples
    --------
    >>> rdf_format_for_media_type("text/turtle; charset=utf-8").name
    'ttl'
    """
    media = media_type.split(";")[0].strip().lower()
    return next((f for f in rdf_formats() if media in f.media_types), None)


def results_formats() -> list[ResultsFormat]:
    """The registered SPARQL results formats, in registration order."""
    return list(_RESULTS.values())


def results_names() -> list[str]:
    """The names of the SPARQL results formats, in registration order.

    Examples
    --------
    >>> results_names()
    ['json', 'csv', 'tsv', 'xml', 'table']
    """
    return list(_RESULTS)


def results_format(name: str) -> ResultsFormat:
    """The SPARQL results format called ``name`` (in any case); raises UnknownFormatError naming the choices.

    Examples
    --------
    >>> results_format("TSV").media_type
    'text/tab-separated-values'
    """
    try:
        return _RESULTS[name.lower()]
    except KeyError:
        raise UnknownFormatError(f"unknown result format {name!r}; use one of {', '.join(_RESULTS)}") from None


@functools.lru_cache(maxsize=64)
def results_format_for_media_type(media_type: str) -> ResultsFormat | None:
    """The SPARQL results format with this media type, or None."""
    media = media_type.split(";")[0].strip().lower()
    return next((f for f in _RESULTS.values() if media in f.media_types), None)


def negotiate(accept: str | None, offered, default: str) -> str | None:
    """The offered media type an Accept header prefers (RFC 9110), ``default`` when it names none.

    Each offered type takes the q-value of the most specific range that matches it (``text/csv``, then
    ``text/*``, then ``*/*``); the highest q wins, and among equals the one the header names first, then
    the one offered first. A type whose q is 0 is refused.

    Parameters
    ----------
    accept : str or None
        The Accept header.
    offered : iterable of str
        The media types the endpoint can answer with, the one it prefers first.
    default : str
        The answer when there is no Accept header.

    Returns
    -------
    media_type : str or None
        None when the header accepts none of the offered types (the caller answers 406).

    Examples
    --------
    >>> offered = ["application/sparql-results+json", "application/sparql-results+xml", "text/csv"]
    >>> negotiate("application/sparql-results+xml;q=0.1, application/sparql-results+json", offered, offered[0])
    'application/sparql-results+json'
    >>> negotiate("text/*;q=0.5, */*;q=0.1", offered, offered[0]), negotiate("text/html", offered, offered[0])
    ('text/csv', None)
    """
    offered = list(dict.fromkeys(offered))
    if not accept or not accept.strip():
        return default
    ranges = []   # (type, subtype, q, position in the header)
    for position, part in enumerate(accept.split(",")):
        fields = [f.strip() for f in part.split(";")]
        media = fields[0].lower()
        if "/" not in media:
            continue
        q = 1.0
        for param in fields[1:]:
            key, _, value = param.partition("=")
            if key.strip().lower() == "q":
                try:
                    q = min(max(float(value), 0.0), 1.0)
                except ValueError:
                    q = 0.0
        kind, sub = media.split("/", 1)
        ranges.append((kind, sub, q, position))
    best = None
    for rank, media in enumerate(offered):
        kind, sub = media.split("/", 1)
        matches = [(2 if (k, s) == (kind, sub) else 1 if k == kind and s == "*" else 0, q, pos)
                   for k, s, q, pos in ranges if (k, s) in ((kind, sub), (kind, "*"), ("*", "*"))]
        if not matches:
            continue
        _, q, pos = max(matches)   # the most specific range decides
        key = (q, -pos, -rank)
        if q > 0 and (best is None or key > best[0]):
            best = (key, media)
    return best[1] if best else None


# N3 is read (some tools write Turtle as .n3) but not offered for export: its rules and formulae are not RDF.
for _fmt in (
    RdfFormat("ttl", ("turtle",), (".ttl", ".turtle"), ("text/turtle",), ox.RdfFormat.TURTLE, "turtle",
              prefixes=True),
    RdfFormat("owl", ("rdf", "xml"), (".owl", ".rdf", ".xml"), ("application/rdf+xml",), ox.RdfFormat.RDF_XML, "xml",
              prefixes=True),
    RdfFormat("jsonld", ("json-ld",), (".jsonld", ".json-ld", ".json"), ("application/ld+json",),
              ox.RdfFormat.JSON_LD, "json-ld"),
    RdfFormat("nt", (), (".nt",), ("application/n-triples",), ox.RdfFormat.N_TRIPLES, "nt"),
    RdfFormat("nq", (), (".nq",), ("application/n-quads",), ox.RdfFormat.N_QUADS, "nquads", quads=True),
    RdfFormat("trig", (), (".trig",), ("application/trig",), ox.RdfFormat.TRIG, "trig", quads=True, prefixes=True),
    RdfFormat("n3", (), (".n3",), ("text/n3",), ox.RdfFormat.N3, "n3", exportable=False),
):
    register_rdf(_fmt)

for _res in (
    ResultsFormat("json", ("application/sparql-results+json", "application/json"), ox.QueryResultsFormat.JSON),
    ResultsFormat("csv", ("text/csv",), ox.QueryResultsFormat.CSV),
    ResultsFormat("tsv", ("text/tab-separated-values",), ox.QueryResultsFormat.TSV),
    ResultsFormat("xml", ("application/sparql-results+xml",), ox.QueryResultsFormat.XML),
    ResultsFormat("table", (), None),
):
    register_results(_res)
del _fmt, _res

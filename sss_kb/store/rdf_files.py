"""Reading RDF files whole: the format from its name or suffix, and every quad parsed before any is stored."""

from __future__ import annotations

import os
from pathlib import Path

import pyoxigraph as ox

from .. import formats
from ..formats import RdfFormat
from .errors import LoadError


def rdf_format_for(path: str | os.PathLike, fmt: str | None = None) -> RdfFormat:
    """The RDF format named by ``fmt``, or else guessed from the file name's suffix.

    Parameters
    ----------
    path : str or path-like
        The file; only its suffix is read.
    fmt : str, optional
        A format name or alias of :mod:`sss_kb.formats` (``ttl``, ``owl``, ``jsonld``...).

    Returns
    -------
    fmt : sss_kb.formats.RdfFormat

    Raises
    ------
    LoadError
        When the name is unknown or the suffix names no format.

    Examples
    --------
    >>> rdf_format_for("scene.ttl").name
    'ttl'
    >>> rdf_format_for("scene.txt", "RDF").name
    'owl'
    """
    if fmt:
        try:
            return formats.rdf_format(fmt)
        except formats.UnknownFormatError as exc:
            raise LoadError(str(exc)) from None
    suffix = Path(path).suffix
    found = formats.rdf_format_for_suffix(suffix)
    if found is None:
        raise LoadError(f"{path}: cannot tell the RDF format from the extension {suffix.lower().lstrip('.')!r}; "
                        f"name it with --format ({', '.join(formats.rdf_names())})")
    return found


def parse_rdf_file(path: str | os.PathLike, fmt: str | None = None, graph: str | None = None) -> list[ox.Quad]:
    """Parse a whole RDF file in memory; a syntax error names the file and line.

    Parameters
    ----------
    path : str or path-like
        The RDF file.
    fmt : str, optional
        Its format's name (:mod:`sss_kb.formats`); guessed from the suffix when None.
    graph : str, optional
        The graph IRI that triples are put in (quad formats keep their own graphs); default graph when None.

    Returns
    -------
    quads : list of pyoxigraph.Quad

    Examples
    --------
    >>> import tempfile
    >>> turtle = ("@prefix sss: <https://w3id.org/sss/ontology#> .\\n"
    ...           "<https://w3id.org/sss/data/b1> a sss:Building ; sss:buildingLevels 3 .\\n")
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp) / "scene.ttl"
    ...     _ = path.write_text(turtle)
    ...     quads = parse_rdf_file(path, graph="https://w3id.org/sss/graph/ingest/1")
    >>> len(quads), quads[0].graph_name.value, quads[1].object.value
    (2, 'https://w3id.org/sss/graph/ingest/1', '3')
    """
    path = Path(path)
    if not path.is_file():
        raise LoadError(f"{path}: no such file")
    syntax = rdf_format_for(path, fmt)
    with path.open("rb") as f:
        if syntax.oxigraph == ox.RdfFormat.RDF_XML:
            _check_well_formed_xml(f, str(path))
            f.seek(0)
        return _parse(f, str(path), syntax, graph, path.resolve().as_uri())


def parse_rdf_data(data: bytes, fmt: str, *, name: str = "request body", graph: str | None = None,
                   base_iri: str | None = None) -> list[ox.Quad]:
    """Parse an RDF document held in memory (an HTTP body), as :func:`parse_rdf_file` parses a file.

    Parameters
    ----------
    data : bytes
        The document.
    fmt : str
        Its format's name (:mod:`sss_kb.formats`).
    name : str, optional
        What an error message calls the document.
    graph : str, optional
        The graph IRI that triples are put in; default graph when None.
    base_iri : str, optional
        The IRI relative IRIs resolve against.

    Examples
    --------
    >>> parse_rdf_data(b"<a> <urn:p> 1 .", "ttl", base_iri="http://h/store/x")[0].subject.value
    'http://h/store/a'
    >>> try:
    ...     parse_rdf_data(b"<urn:s> <urn:p> .", "ttl")
    ... except LoadError as exc:
    ...     print(exc)
    request body:1: syntax error: Parser error at line 1 column 17: . is not a valid RDF object; nothing was loaded
    """
    import io

    syntax = formats.rdf_format(fmt)
    if syntax.oxigraph == ox.RdfFormat.RDF_XML:
        _check_well_formed_xml(io.BytesIO(data), name)
    return _parse(io.BytesIO(data), name, syntax, graph, base_iri)


def _parse(readable, name: str, syntax, graph: str | None, base_iri: str | None) -> list[ox.Quad]:
    target = ox.NamedNode(graph) if graph else ox.DefaultGraph()
    try:
        return [q if syntax.quads else ox.Quad(q.subject, q.predicate, q.object, target)
                for q in ox.parse(readable, format=syntax.oxigraph, base_iri=base_iri)]
    except SyntaxError as exc:
        line = getattr(exc, "lineno", None)
        where = f"{name}:{line}" if line else name
        msg = exc.msg if hasattr(exc, "msg") else exc
        raise LoadError(f"{where}: syntax error: {msg}; nothing was loaded") from exc
    except (ValueError, UnicodeDecodeError) as exc:
        raise LoadError(f"{name}: cannot parse as {syntax.oxigraph.name}: {exc}; nothing was loaded") from exc


def _check_well_formed_xml(readable, name: str) -> None:
    """Oxigraph's RDF/XML parser accepts a truncated document silently; expat does not."""
    import xml.parsers.expat

    parser = xml.parsers.expat.ParserCreate()
    try:
        parser.ParseFile(readable)
    except xml.parsers.expat.ExpatError as exc:
        raise LoadError(f"{name}:{exc.lineno}: malformed XML: {xml.parsers.expat.errors.messages[exc.code]}; "
                        "nothing was loaded") from None

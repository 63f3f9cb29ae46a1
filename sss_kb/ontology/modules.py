"""The SSS ontology's Turtle modules, and the merged graph that the release file and the knowledge base hold.

The modules live in the top-level ``ontology/`` folder, installed as the
package data ``sss_kb.ontology_files`` so that a normal (non-editable)
install finds them too.
"""

from __future__ import annotations

import re
from importlib import resources
from pathlib import Path

from rdflib import Graph, Literal, URIRef
from rdflib.namespace import OWL, RDFS

from ..vocab import ONTOLOGY_IRI, PREFIXES, VERSION_IRI

# Import order: each module only imports modules listed before it.
MODULES = ("core", "hdm", "robot", "space", "rcc8", "usar")
TOP_MODULE = "sss"


class OntologyError(ValueError):
    """An ontology file that cannot be parsed; the message names file and line."""


def ontology_dir() -> Path:
    """The folder holding the Turtle modules and ``catalog-v001.xml``.

    Returns
    -------
    path : Path
        The installed package data ``sss_kb.ontology_files`` (the ``ontology/`` folder of a checkout).

    Examples
    --------
    >>> (ontology_dir() / "catalog-v001.xml").is_file()
    True
    """
    return Path(str(resources.files("sss_kb.ontology_files")))


def module_path(name: str) -> Path:
    """The Turtle file of a module.

    Parameters
    ----------
    name : str
        The module's short name: one of :data:`MODULES` (``core``, ``rcc8``...) or ``sss``, the top module.

    Returns
    -------
    path : Path
        ``<name>.ttl`` in :func:`ontology_dir`.

    Examples
    --------
    >>> path = module_path("rcc8")
    >>> path.name, path.is_file()
    ('rcc8.ttl', True)
    """
    return ontology_dir() / f"{name}.ttl"


def module_iri(name: str) -> str:
    """The ontology IRI of a module.

    Parameters
    ----------
    name : str
        The module's short name, as for :func:`module_path`.

    Returns
    -------
    iri : str
        The top module's IRI is the ontology's; each other module's is that IRI followed by ``/<name>``.

    Examples
    --------
    >>> module_iri("rcc8"), module_iri("sss")
    ('https://w3id.org/sss/ontology/rcc8', 'https://w3id.org/sss/ontology')
    """
    return ONTOLOGY_IRI if name == TOP_MODULE else f"{ONTOLOGY_IRI}/{name}"


def parse_turtle_file(path: Path) -> Graph:
    r"""Parse one Turtle file, turning a syntax error into an OntologyError with its line.

    Parameters
    ----------
    path : Path
        The Turtle file.

    Returns
    -------
    graph : rdflib.Graph

    Raises
    ------
    OntologyError
        When the file is not valid Turtle; the message starts with ``<path>:<line>``.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     good, bad = Path(tmp) / "good.ttl", Path(tmp) / "bad.ttl"
    ...     _ = good.write_text("<urn:ex:room> <urn:ex:contains> <urn:ex:wall> .")
    ...     _ = bad.write_text("<urn:ex:room> <urn:ex:contains> <urn:ex:wall> .\n<urn:ex:room> <urn:ex:contains> .")
    ...     print(len(parse_turtle_file(good)))
    ...     try:
    ...         parse_turtle_file(bad)
    ...     except OntologyError as err:
    ...         print(str(err).startswith(f"{bad}:2: cannot parse Turtle"))
    1
    True
    """
    g = Graph()
    try:
        g.parse(path, format="turtle")
    except Exception as exc:  # rdflib raises several types; all mean a bad file
        line = _line_of(exc)
        where = f"{path}:{line}" if line else str(path)
        raise OntologyError(f"{where}: cannot parse Turtle: {exc}") from exc
    return g


def _line_of(exc: Exception) -> int | None:
    m = re.search(r"line (\d+)", str(exc))
    if m:
        return int(m.group(1))
    return getattr(exc, "lines", None)


def load_modules() -> dict[str, Graph]:
    """Every module, parsed, by short name (top module included).

    Returns
    -------
    modules : dict of str to rdflib.Graph
        The graph of each module of :data:`MODULES` and of the top module ``sss``.

    Raises
    ------
    OntologyError
        When a module is not valid Turtle.

    Examples
    --------
    >>> sorted(load_modules())
    ['core', 'hdm', 'rcc8', 'robot', 'space', 'sss', 'usar']
    """
    return {name: parse_turtle_file(module_path(name)) for name in (TOP_MODULE, *MODULES)}


def merged_graph(modules: dict[str, Graph] | None = None) -> Graph:
    """All modules in one graph with a single ``owl:Ontology`` header and no imports.

    This is the release that tools which do not follow ``owl:imports`` load.

    Parameters
    ----------
    modules : dict of str to rdflib.Graph, optional
        The parsed modules (:func:`load_modules`); read from ``ontology/`` when None.

    Returns
    -------
    graph : rdflib.Graph
        With the SSS prefixes bound and ``owl:versionIRI`` the current version.

    Examples
    --------
    >>> from rdflib.namespace import RDF
    >>> g = merged_graph()
    >>> len(list(g.subjects(RDF.type, OWL.Ontology)))
    1
    """
    modules = modules or load_modules()
    merged = Graph()
    for prefix, iri in PREFIXES.items():
        merged.bind(prefix, iri)
    headers = {URIRef(module_iri(n)) for n in modules}
    for g in modules.values():
        for s, p, o in g:
            if s in headers:
                continue  # module headers are replaced by the release header below
            merged.add((s, p, o))
    top = URIRef(ONTOLOGY_IRI)
    for p, o in modules[TOP_MODULE].predicate_objects(top):
        if p not in (OWL.imports, OWL.versionIRI):
            merged.add((top, p, o))
    merged.add((top, OWL.versionIRI, URIRef(VERSION_IRI)))
    merged.add((top, RDFS.comment, Literal(
        "Release file: all SSS modules merged into one document, for tools that do not follow owl:imports. "
        "Generated by `sss ontology build`; edit the Turtle modules instead.", lang="en")))
    return merged

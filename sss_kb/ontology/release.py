"""The single-file release of the ontology (``ontology/release/sss.owl``), for tools that do not follow imports."""

from __future__ import annotations

from pathlib import Path

from .modules import merged_graph, ontology_dir

RELEASE_NAME = "sss.owl"


def default_release_path() -> Path:
    """Where the release file lives: ``ontology/release/sss.owl``.

    Returns
    -------
    path : Path
        The release file in the ``release`` folder of :func:`~sss_kb.ontology.modules.ontology_dir`.

    Examples
    --------
    >>> path = default_release_path()
    >>> path.parent.name, path.name
    ('release', 'sss.owl')
    """
    return ontology_dir() / "release" / RELEASE_NAME


def build_release(out: Path | None = None) -> Path:
    """Write the merged ontology (:func:`~sss_kb.ontology.modules.merged_graph`) as RDF/XML.

    Parameters
    ----------
    out : Path, optional
        The file to write; :func:`default_release_path` when None. It is replaced whole or not at all.

    Returns
    -------
    path : Path
        The file written.

    Examples
    --------
    >>> import tempfile
    >>> from rdflib import Graph
    >>> from rdflib.namespace import OWL, RDF
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = build_release(Path(tmp) / "sss.owl")
    ...     g = Graph().parse(path, format="xml")
    >>> path.name, len(list(g.subjects(RDF.type, OWL.Ontology))), len(list(g.objects(None, OWL.imports)))
    ('sss.owl', 1, 0)
    """
    out = Path(out) if out else default_release_path()
    out.parent.mkdir(parents=True, exist_ok=True)
    data = merged_graph().serialize(format="xml", encoding="utf-8")
    tmp = out.with_suffix(out.suffix + ".tmp")
    tmp.write_bytes(data)
    tmp.replace(out)
    return out

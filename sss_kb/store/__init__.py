"""The knowledge base: an Oxigraph store with one named graph per ingest.

Graphs
------
- ``https://w3id.org/sss/graph/ontology``: the merged SSS ontology;
- ``https://w3id.org/sss/graph/ingest/<id>``: one per ingest, holding the
  ingested facts and their PROV-O record (source, time, robot, scanner);
- ``https://w3id.org/sss/graph/inferred``: facts that rules and reasoners add.

Every query runs on Oxigraph's SPARQL engine with the default graph as the
union of all graphs, so a command post need not know the graph names.
An ingest is one Oxigraph transaction: it commits entirely or not at all.
"""

from __future__ import annotations

import os
from pathlib import Path

from .embedded import IngestResult, KnowledgeBase
from .errors import KnowledgeBaseError, LoadError, QueryError
from .provenance import provenance_quads
from .rdf_files import parse_rdf_file, rdf_format_for

DEFAULT_DATA_DIR = "./sss-data"


def data_dir_from_env(explicit: str | os.PathLike | None = None) -> Path:
    """The knowledge base directory: ``explicit`` (``--data DIR``), else ``$SSS_DATA``, else ``./sss-data``.

    Parameters
    ----------
    explicit : str or path-like, optional
        The directory given on the command line; an empty value counts as none.

    Returns
    -------
    directory : Path
        Where the store lives; it need not exist yet.

    Examples
    --------
    >>> from unittest import mock
    >>> with mock.patch.dict(os.environ, {"SSS_DATA": "/srv/sss-kb"}):
    ...     data_dir_from_env("kb").as_posix(), data_dir_from_env().as_posix()
    ('kb', '/srv/sss-kb')
    >>> with mock.patch.dict(os.environ):
    ...     _ = os.environ.pop("SSS_DATA", None)
    ...     data_dir_from_env().as_posix()
    'sss-data'
    """
    return Path(explicit or os.environ.get("SSS_DATA") or DEFAULT_DATA_DIR)


__all__ = ["DEFAULT_DATA_DIR", "IngestResult", "KnowledgeBase", "KnowledgeBaseError", "LoadError", "QueryError",
           "data_dir_from_env", "parse_rdf_file", "provenance_quads", "rdf_format_for"]

"""The knowledge base: an Oxigraph store (embedded, or a remote SPARQL store) with one named graph per ingest.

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
from .remote import RemoteStore, StoreUnavailable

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


def open_knowledge_base(data: str | os.PathLike | None = None, store: str | None = None, *,
                        query_endpoint: str | None = None, update_endpoint: str | None = None,
                        store_endpoint: str | None = None, union: str = "oxigraph") -> KnowledgeBase:
    """The knowledge base the command line names: ``store`` (``--store URL``), else ``data`` (``--data DIR``),
    else ``$SSS_STORE``, else ``$SSS_DATA``, else ``./sss-data``.

    Parameters
    ----------
    data : str or path-like, optional
        The knowledge base directory given on the command line.
    store : str, optional
        The URL of a remote SPARQL store given on the command line (``http://host:7878`` for
        ``oxigraph serve``).
    query_endpoint, update_endpoint, store_endpoint, union : optional
        The remote store's endpoints and union, as :class:`RemoteStore` takes them; only with a store.

    Returns
    -------
    kb : KnowledgeBase
        Open; a remote store has answered.

    Raises
    ------
    StoreUnavailable
        The remote store does not answer.

    Examples
    --------
    >>> from unittest import mock
    >>> with mock.patch.dict(os.environ, {"SSS_STORE": "http://127.0.0.1:1"}):
    ...     kb = open_knowledge_base()
    Traceback (most recent call last):
    ...
    sss_kb.store.remote.StoreUnavailable: cannot reach the store at http://127.0.0.1:1: [Errno 111] Connection refused
    """
    url = store or (None if data else os.environ.get("SSS_STORE"))
    endpoints = {"query_endpoint": query_endpoint, "update_endpoint": update_endpoint,
                 "store_endpoint": store_endpoint}
    if url:
        return KnowledgeBase(store=RemoteStore(url, **endpoints, union=union))
    named = [k for k, v in endpoints.items() if v] + (["union"] if union != "oxigraph" else [])
    if named:
        raise KnowledgeBaseError(f"{', '.join(named)} given without a remote store (--store URL or $SSS_STORE)")
    return KnowledgeBase(data_dir_from_env(data))


__all__ = ["DEFAULT_DATA_DIR", "IngestResult", "KnowledgeBase", "KnowledgeBaseError", "LoadError", "QueryError",
           "RemoteStore", "StoreUnavailable", "data_dir_from_env", "open_knowledge_base", "parse_rdf_file",
           "provenance_quads", "rdf_format_for"]

"""``GET /graphs`` lists the ingests; ``POST /graphs`` loads an RDF document as one ingest."""

from __future__ import annotations

from fastapi import APIRouter, Depends, HTTPException, Request
from starlette.concurrency import run_in_threadpool

from ...formats import is_rdf_name, rdf_format_for_media_type, rdf_formats
from ...store import KnowledgeBase
from ..auth import require_write
from ..bodies import content_type, read_body
from ..deps import Limits, get_kb, get_limits
from ..errors import problems
from ..models import Graphs, Ingested

router = APIRouter(tags=["graphs"])

# A document holding named graphs of its own is not one ingest: only triple formats are read by media type.
UPLOAD_TYPES = [m for f in rdf_formats(quads=False) for m in f.media_types]


@router.get("/graphs", response_model=Graphs)
def graphs(kb: KnowledgeBase = Depends(get_kb)) -> Graphs:
    """The named graphs, and each ingest with its source, time, robot and size."""
    return Graphs(graphs=kb.graphs(), ingests=kb.ingests())


def _upload_format(format: str | None, ctype: str) -> str:
    found = rdf_format_for_media_type(ctype) if ctype in UPLOAD_TYPES else None
    fmt = format or (found.name if found else None)
    if fmt is None or not is_rdf_name(fmt):
        raise HTTPException(415, f"name the RDF format with ?format= or a Content-Type of "
                            f"{', '.join(UPLOAD_TYPES)} (got {ctype or 'none'})")
    return fmt


@router.post("/graphs", status_code=201, response_model=Ingested, dependencies=[Depends(require_write)],
             responses=problems(400, 401, 403, 413, 415, 422),
             openapi_extra={"requestBody": {"required": True,
                                            "content": {m: {"schema": {"type": "string"}} for m in UPLOAD_TYPES}}})
async def ingest(request: Request, graph: str | None = None, format: str | None = None, robot: str | None = None,
                 scanner: str | None = None, replace: bool = False, source: str | None = None,
                 kb: KnowledgeBase = Depends(get_kb), limits: Limits = Depends(get_limits)) -> Ingested:
    """Load the request body as one ingest, all or nothing; its format from ``format`` or the Content-Type.

    ``graph`` names the graph (default: a new ingest graph), ``robot`` and ``scanner`` the PROV-O agents,
    ``replace`` allows replacing a graph that holds data, ``source`` names where the data came from.
    """
    fmt = _upload_format(format, content_type(request))
    data = await read_body(request, limits.max_body_bytes)
    if not data.strip():
        raise HTTPException(400, "empty request body: nothing to load")
    result = await run_in_threadpool(kb.load_data, data, fmt, source=source, graph=graph, robot=robot,
                                     scanner=scanner, replace=replace)
    return Ingested(graph=result.graph, triples=result.triples)

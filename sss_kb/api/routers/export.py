"""``GET /export``: the knowledge base, or one graph, in an RDF format."""

from __future__ import annotations

from fastapi import APIRouter, Depends, HTTPException, Response

from ...formats import rdf_format, rdf_formats
from ...store import KnowledgeBase
from ..deps import get_kb
from ..errors import problems

router = APIRouter(tags=["export"])

EXPORT_FORMATS = [f.name for f in rdf_formats(exportable=True)]


@router.get("/export", response_class=Response,
            responses={200: {"description": "The knowledge base as RDF",
                             "content": {f.media_type: {} for f in rdf_formats(exportable=True)}},
                       **problems(400, 422)})
def export(format: str = "ttl", graph: str | None = None, ontology: bool = True,
           kb: KnowledgeBase = Depends(get_kb)) -> Response:
    """The knowledge base as ``format`` (ttl, owl, jsonld, nt, nq or trig); ``graph`` alone when given,
    without the ontology graph when ``ontology`` is false."""
    if format not in EXPORT_FORMATS:
        raise HTTPException(400, f"unknown export format {format!r}; use one of {', '.join(EXPORT_FORMATS)}")
    return Response(kb.export(format, graph=graph, include_ontology=ontology),
                    media_type=rdf_format(format).media_type)

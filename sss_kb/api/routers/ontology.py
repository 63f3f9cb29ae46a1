"""``GET /ontology``: the merged release; ``POST /ontology/check``: the `sss ontology check` report."""

from __future__ import annotations

from fastapi import APIRouter, Depends, Request, Response

from ...formats import negotiate, rdf_format, rdf_format_for_media_type
from ...store import KnowledgeBase
from ..deps import get_kb
from ..errors import problem, problems
from ..models import OntologyCheck

router = APIRouter(prefix="/ontology", tags=["ontology"])

_RDF_XML = rdf_format("owl")
# RDF/XML first: Protégé's "open from URL" asks for any type, and reads it best
_OFFERED = [_RDF_XML.media_type, rdf_format("ttl").media_type]


@router.get("", response_class=Response,
            responses={200: {"description": "The merged ontology", "content": {m: {} for m in _OFFERED}},
                       **problems(406)})
def ontology_release(request: Request) -> Response:
    """The merged ontology release, in RDF/XML (the default) or Turtle by ``Accept``, e.g. for Protégé's
    "open from URL"."""
    from ...ontology import merged_graph

    accept = request.headers.get("accept", "")
    chosen = negotiate(accept, _OFFERED, _RDF_XML.media_type)
    if chosen is None:
        return problem(406, f"the ontology is served as {' or '.join(_OFFERED)}, not {accept}")
    fmt = rdf_format_for_media_type(chosen)
    return Response(merged_graph().serialize(format=fmt.rdflib, encoding="utf-8"), media_type=fmt.media_type)


@router.post("/check", response_model=OntologyCheck, responses=problems(422))
def ontology_check(profile: bool = False, kb: KnowledgeBase = Depends(get_kb)) -> OntologyCheck:
    """HermiT (and with ``profile`` the OWL 2 DL profile) over the ontology and the stored data."""
    from ...ontology import check_ontology

    report = check_ontology(kb.data_graph(), profile=profile)
    return OntologyCheck(ok=report.ok, consistent=report.consistent, in_owl2_dl=report.in_owl2_dl,
                         findings=[vars(f) for f in report.findings], individuals=report.named_individuals())

"""``GET /ontology``: the merged release; ``POST /ontology/check``: the `sss ontology check` report."""

from __future__ import annotations

from fastapi import APIRouter, Depends, Response

from ...formats import rdf_format
from ...store import KnowledgeBase
from ..deps import get_kb
from ..errors import problems
from ..models import OntologyCheck

router = APIRouter(prefix="/ontology", tags=["ontology"])

_RDF_XML = rdf_format("owl")


@router.get("", response_class=Response,
            responses={200: {"description": "The merged ontology", "content": {_RDF_XML.media_type: {}}}})
def ontology_release() -> Response:
    """The merged ontology release in RDF/XML, e.g. for Protégé's "open from URL"."""
    from ...ontology import merged_graph

    return Response(merged_graph().serialize(format=_RDF_XML.rdflib, encoding="utf-8"),
                    media_type=_RDF_XML.media_type)


@router.post("/check", response_model=OntologyCheck, responses=problems(422))
def ontology_check(profile: bool = False, kb: KnowledgeBase = Depends(get_kb)) -> OntologyCheck:
    """HermiT (and with ``profile`` the OWL 2 DL profile) over the ontology and the stored data."""
    from ...ontology import check_ontology

    report = check_ontology(kb.data_graph(), profile=profile)
    return OntologyCheck(ok=report.ok, consistent=report.consistent, in_owl2_dl=report.in_owl2_dl,
                         findings=[vars(f) for f in report.findings], individuals=report.named_individuals())

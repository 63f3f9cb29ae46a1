"""``GET /health``: whether the server is up, and what it holds."""

from __future__ import annotations

from fastapi import APIRouter, Depends

from ... import __version__
from ...store import KnowledgeBase
from ..deps import get_kb
from ..models import Health

router = APIRouter(tags=["health"])


@router.get("/health", response_model=Health)
def health(kb: KnowledgeBase = Depends(get_kb)) -> Health:
    """Status, SSS version, the stored ontology's version IRI and the number of quads."""
    return Health(status="ok", version=__version__, ontology=kb.ontology_version(), quads=len(kb))

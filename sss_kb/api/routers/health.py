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
    """Status, SSS version, where the knowledge base is kept, the stored ontology's version IRI and the number
    of quads; 502 when the remote store it is kept in does not answer."""
    store = kb.store.url if kb.remote else str(kb.path) if kb.path else "memory"
    return Health(status="ok", version=__version__, store=store, ontology=kb.ontology_version(), quads=len(kb))

"""``GET /health``: whether the server is up, and what it holds."""

from __future__ import annotations

from fastapi import APIRouter, Depends, Query

from ... import __version__
from ...allocator import allocator
from ...store import KnowledgeBase
from ..deps import get_kb
from ..errors import problems
from ..models import Health

router = APIRouter(tags=["health"])


@router.get("/health", response_model=Health, responses=problems(422))
def health(kb: KnowledgeBase = Depends(get_kb),
           quads: bool = Query(False, description="also count the quads (it reads the whole store: "
                                                  "seconds on millions of quads, so monitors leave it out)")
           ) -> Health:
    """Status, SSS version, where the knowledge base is kept and the stored ontology's version IRI (read from
    the store, so a remote store that does not answer gives 502); the number of quads when asked."""
    store = kb.store.url if kb.remote else str(kb.path) if kb.path else "memory"
    return Health(status="ok", version=__version__, store=store, ontology=kb.ontology_version(),
                  quads=len(kb) if quads else None, allocator=allocator())

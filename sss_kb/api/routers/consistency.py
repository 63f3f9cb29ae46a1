"""``GET /consistency``: the `sss consistency` report, the RCC8 conflicts named fact by fact."""

from __future__ import annotations

from fastapi import APIRouter, Depends, HTTPException

from ...store import KnowledgeBase
from ..deps import get_kb
from ..errors import problems
from ..models import Consistency

router = APIRouter(tags=["consistency"])

MAX_CONFLICTS = 1000   # each conflict costs a QuickXplain search; a report is read by a person


@router.get("/consistency", response_model=Consistency, responses=problems(400, 413, 422))
def consistency(hermit: bool = True, implied_dc: bool = False, max_conflicts: int = 10,
                kb: KnowledgeBase = Depends(get_kb)) -> Consistency:
    """The RCC8 network over every asserted relation (``implied_dc``: DC between unrelated boxed individuals),
    and with ``hermit`` HermiT over the ontology and the data; at most ``max_conflicts`` conflicts."""
    from ...consistency import check_consistency

    if not 0 < max_conflicts <= MAX_CONFLICTS:
        raise HTTPException(400, f"max_conflicts must be between 1 and {MAX_CONFLICTS}, got {max_conflicts}")
    try:
        report = check_consistency(kb, hermit=hermit, implied_dc=implied_dc, max_conflicts=max_conflicts)
    except ValueError as exc:   # implied DC over too many boxed individuals
        raise HTTPException(413, str(exc)) from None
    return Consistency.model_validate(report.to_dict())

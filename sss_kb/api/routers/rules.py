"""``GET /rules`` lists the inference rules; ``POST /rules/run`` runs them into the inferred graph;
``GET /validate`` checks the data against the SHACL shapes."""

from __future__ import annotations

from fastapi import APIRouter, Depends
from starlette.concurrency import run_in_threadpool

from ...store import KnowledgeBase
from ..auth import require_write
from ..deps import get_kb
from ..errors import problems
from ..models import RuleInfo, RulesRun, Validation

router = APIRouter(tags=["rules"])


@router.get("/rules", response_model=list[RuleInfo])
def rules() -> list[RuleInfo]:
    """The SHACL-AF rules of ``rules/inference``, in the order they run."""
    from ...rules import load_rules

    return [RuleInfo(iri=r.iri, label=r.label, order=r.order, targets=list(r.targets)) for r in load_rules()]


@router.post("/rules/run", response_model=RulesRun, dependencies=[Depends(require_write)],
             responses=problems(401, 403))
async def run(kb: KnowledgeBase = Depends(get_kb)) -> RulesRun:
    """Run the rules to their fixpoint; the inferred graph and its provenance are replaced in one transaction."""
    from ...rules import run_rules

    report = await run_in_threadpool(run_rules, kb)
    return RulesRun.model_validate(report.to_dict())


@router.get("/validate", response_model=Validation)
def validate(kb: KnowledgeBase = Depends(get_kb)) -> Validation:
    """The asserted and inferred data against the SHACL shapes of ``rules/shapes.ttl``: each violation's focus
    node, path and message (``sss kb validate``)."""
    from ...rules import validate_store

    violations = validate_store(kb.store)
    return Validation(conforms=not violations, violations=[v.__dict__ for v in violations])

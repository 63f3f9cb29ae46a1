"""``POST /simulate`` runs the semantic simulator and stores its contact events (write token);
``POST /simulate/hypothesis`` tries a collapse on a copy of the site and writes nothing. Each is one call
of :mod:`sss_kb.simulation.run`."""

from __future__ import annotations

from fastapi import APIRouter, Depends
from starlette.concurrency import run_in_threadpool

from ...store import KnowledgeBase
from ..auth import require_write
from ..deps import get_kb
from ..errors import problems
from ..models import HypothesisRequest, SimulateRequest

router = APIRouter(tags=["simulation"])


def _simulate(kb: KnowledgeBase, r: SimulateRequest) -> dict:
    from ...planning import NoPath
    from ...simulation.run import simulate_on_site
    from ...store import KnowledgeBaseError

    try:
        return simulate_on_site(kb, robot=r.robot, start=r.start, goal=r.goal, waypoints=r.waypoints, size=r.size,
                                speed=r.speed, step=r.step, method=r.method, max_slope_deg=r.max_slope,
                                virtual=r.virtual, store=True, start_time=r.time)
    except (NoPath, ValueError) as exc:
        if isinstance(exc, KnowledgeBaseError):
            raise
        raise KnowledgeBaseError(str(exc)) from None


@router.post("/simulate", status_code=201, dependencies=[Depends(require_write)],
             responses=problems(400, 401, 403, 422))
async def simulate(request: SimulateRequest, kb: KnowledgeBase = Depends(get_kb)) -> dict:
    """Move a robot (or a virtual box) along a path planned between ``from`` and ``to``, or along
    ``waypoints``, and store every RCC8 transition of its box against the site's objects and the latest
    scan's space cells as a contact event in the run's own graph (``sss simulate``)."""
    return await run_in_threadpool(_simulate, kb, request)


def _hypothesis(kb: KnowledgeBase, r: HypothesisRequest) -> dict:
    from ...simulation.run import collapse_hypothesis
    from ...store import KnowledgeBaseError

    try:
        return collapse_hypothesis(kb, r.building, start=r.start, goal=r.goal, robot=r.robot,
                                   max_slope_deg=r.max_slope, heap_height=r.heap_height, block=r.block,
                                   method=r.method, step=r.step, seed=r.seed)
    except ValueError as exc:
        if isinstance(exc, KnowledgeBaseError):
            raise
        raise KnowledgeBaseError(str(exc)) from None


@router.post("/simulate/hypothesis", responses=problems(400, 422))
async def hypothesis(request: HypothesisRequest, kb: KnowledgeBase = Depends(get_kb)) -> dict:
    """If ``building`` collapses into a heap ``heap_height`` high (pybullet lets its rubble fall), is the path
    between ``from`` and ``to`` still open? ``open``, the blocking building and where, the debris, and a
    way around it or the reason there is none; tried on a copy, nothing is written (``sss simulate
    --collapse``)."""
    return await run_in_threadpool(_hypothesis, kb, request)

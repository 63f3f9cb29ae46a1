"""``POST /plan`` plans a ground robot's path across the site's terrain; ``GET /terrain`` gives that terrain
as CoverageJSON. Each is one call of :mod:`sss_kb.planning`."""

from __future__ import annotations

import json

from fastapi import APIRouter, Depends, Query, Response
from starlette.concurrency import run_in_threadpool

from ...store import KnowledgeBase
from ..deps import get_kb
from ..errors import problems
from ..models import PlanRequest

router = APIRouter(tags=["planning"])

_GEOJSON = {200: {"description": "A GeoJSON Feature: the path as a LineString in site coordinates with "
                                 "length_m, cost_m, climb_m and the robot's limits; without a path, no geometry, "
                                 "found false and the reason",
                  "content": {"application/geo+json": {}}}}


def _plan(kb: KnowledgeBase, request: PlanRequest) -> dict:
    from ...planning import NoPath, no_path_feature, plan_on_site
    from ...store import KnowledgeBaseError

    start, goal, forth, terrain = request.start, request.goal, None, None
    if request.lonlat:   # a map in WGS 84: the ends back to the site's CRS, the path out to WGS 84
        from ...objects import site_transform
        from ...planning import site_terrain

        terrain = site_terrain(kb, scan=request.scan)
        crs = terrain.crs
        back, forth = site_transform(kb, crs, to_wgs84=False), site_transform(kb, crs)
        if back is None:
            raise KnowledgeBaseError("the site's scans have no CRS: give the ends in site metres, without lonlat")
        start, goal = back(*start), back(*goal)
    try:
        feature = plan_on_site(kb, start, goal, robot=request.robot, max_slope_deg=request.max_slope,
                               footprint=tuple(request.footprint) if request.footprint else None,
                               max_step=request.max_step, max_roughness=request.max_roughness, method=request.method,
                               scan=request.scan, unknown_passable=request.unknown_passable,
                               terrain=terrain).geojson()
        if forth is not None:
            feature["geometry"]["coordinates"] = [[round(v, 8) for v in forth(x, y)]
                                                  for x, y in feature["geometry"]["coordinates"]]
        return feature
    except NoPath as exc:
        return no_path_feature(str(exc), getattr(exc, "robot", None))
    except ValueError as exc:   # a request too large for a planner
        if isinstance(exc, KnowledgeBaseError):
            raise
        raise KnowledgeBaseError(str(exc)) from None


@router.post("/plan", response_class=Response, responses={**_GEOJSON, **problems(400, 422)})
async def plan(request: PlanRequest, kb: KnowledgeBase = Depends(get_kb)) -> Response:
    """A path between two points for a robot of the knowledge base (``robot``) or one described by its
    limits, on the terrain of every ingested scan (the latest on top) or of one ``scan``; ``sss plan``."""
    feature = await run_in_threadpool(_plan, kb, request)
    return Response(json.dumps(feature), media_type="application/geo+json")


@router.get("/terrain", response_class=Response, responses={
    200: {"description": "A CoverageJSON Coverage: per cell of the terrain grid, the ground's height, slope, "
                         "roughness and step, and the class that stands on it",
          "content": {"application/prs.coverage+json": {}}},
    **problems(400, 422)})
async def terrain(scan: str | None = Query(None, description="one scan's terrain alone"),
                  kb: KnowledgeBase = Depends(get_kb)) -> Response:
    """The site's terrain: every scan's grid, the latest on top (what ``POST /plan`` plans on)."""
    from extractors.terrain import COVERAGE_MEDIA_TYPE

    from ...planning import site_terrain

    grid = await run_in_threadpool(site_terrain, kb, scan=scan)
    return Response(json.dumps(grid.coverage()), media_type=COVERAGE_MEDIA_TYPE)

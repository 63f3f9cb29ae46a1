"""REST views of the site for other USAR tools: ``/objects`` (filtered), ``/objects/{id}`` (facts,
relations, provenance), ``/objects.geojson`` (footprints for a GIS), ``/relations`` and ``/space``.
Each is one call of :mod:`sss_kb.objects`."""

from __future__ import annotations

import re

from fastapi import APIRouter, Depends, HTTPException, Query, Response
from starlette.concurrency import run_in_threadpool

from ... import objects
from ...store import KnowledgeBase
from ...vocab import DATA
from ..auth import require_write
from ..deps import get_kb
from ..errors import problems
from ..models import BuildingState, ObjectDetail, ObjectRelation, SiteObjects, SpaceAt

router = APIRouter(tags=["objects"])

_ID = re.compile(r"[A-Za-z0-9._~-]+(/[A-Za-z0-9._~-]+)*")


def _numbers(text: str | None, n: int, name: str) -> tuple[float, ...] | None:
    if text is None:
        return None
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != n:
        raise HTTPException(400, f"{name} must be {n} numbers separated by commas, not {text!r}")
    return values


def _filters(area, bbox, damage, victim, limit) -> dict:
    return {"area": area, "bbox": _numbers(bbox, 4, "bbox"), "damage": damage, "victim": victim, "limit": limit}


_AREA = Query(None, description="ground, building, vegetation or other")
_BBOX = Query(None, description="min x,min y,max x,max y: objects whose box overlaps it", examples=["0,0,50,50"])
_DAMAGE = Query(None, description="a damage level: NoDamage, LightDamage, MediumDamage, HeavyDamage, Collapsed")
_VICTIM = Query(None, description="a victim probability: HighVictimProbability, MediumVictimProbability, "
                                  "LowVictimProbability, NoVictims")
_LIMIT = Query(10_000, ge=1, le=objects.MAX_OBJECTS)


@router.get("/objects", response_model=SiteObjects, responses=problems(400, 422))
async def list_objects(area: str | None = _AREA, bbox: str | None = _BBOX, damage: str | None = _DAMAGE,
                       victim: str | None = _VICTIM, limit: int = _LIMIT,
                       kb: KnowledgeBase = Depends(get_kb)) -> SiteObjects:
    """The site's objects, filtered by area class, box, damage level and victim probability."""
    found = await run_in_threadpool(objects.list_objects, kb, **_filters(area, bbox, damage, victim, limit))
    return SiteObjects(count=len(found), objects=found)


@router.get("/objects.geojson", response_class=Response, responses={
    200: {"description": "A GeoJSON FeatureCollection of footprints", "content": {"application/geo+json": {}}},
    **problems(400, 422)})
async def objects_geojson(area: str | None = _AREA, bbox: str | None = _BBOX, damage: str | None = _DAMAGE,
                          victim: str | None = _VICTIM, limit: int = _LIMIT,
                          kb: KnowledgeBase = Depends(get_kb)) -> Response:
    """The objects' footprints as GeoJSON: WGS 84 when the scan has a CRS, else the local frame in metres."""
    import json

    doc = await run_in_threadpool(objects.objects_geojson, kb, **_filters(area, bbox, damage, victim, limit))
    return Response(json.dumps(doc), media_type="application/geo+json")


@router.get("/cells.geojson", response_class=Response, responses={
    200: {"description": "A GeoJSON FeatureCollection of the space cells seen from above", "content": {
        "application/geo+json": {}}}, **problems(400, 422)})
async def cells_geojson(scan: str | None = Query(None, description="a scan's IRI (default: the latest)"),
                        kb: KnowledgeBase = Depends(get_kb)) -> Response:
    """The latest scan's space cells as squares with their status and height range (``z_min``, ``z_max``)."""
    import json

    doc = await run_in_threadpool(objects.cells_geojson, kb, scan=scan)
    return Response(json.dumps(doc), media_type="application/geo+json")


@router.get("/robots", responses=problems(422))
async def robots(kb: KnowledgeBase = Depends(get_kb)) -> list[dict]:
    """The robots: type, label, maximum slope, box size and where their latest scan put them."""
    return await run_in_threadpool(objects.list_robots, kb)


@router.get("/objects/{id:path}", response_model=ObjectDetail, responses=problems(400, 404, 422))
async def object_detail(id: str, kb: KnowledgeBase = Depends(get_kb)) -> ObjectDetail:
    """One object by its id (its IRI after ``https://w3id.org/sss/data/``): every fact about it with its
    graph, its RCC8 relations, the scans that observed it and the rules that inferred facts about it."""
    if not _ID.fullmatch(id) or any(part in (".", "..") for part in id.split("/")):
        raise HTTPException(400, f"{id!r} is not an object id: letters, digits, '._~-' and '/' between them")
    found = await run_in_threadpool(objects.object_detail, kb, f"{DATA}{id}")
    if found is None:
        raise HTTPException(404, f"nothing is known of <{DATA}{id}>")
    return ObjectDetail.model_validate(found)


@router.patch("/objects/{id:path}", dependencies=[Depends(require_write)], responses=problems(400, 401, 403, 422))
async def state_object(id: str, state: BuildingState, kb: KnowledgeBase = Depends(get_kb)) -> dict:
    """What the command post states about a building: checked, its use, the live victims found in it. Written
    to the command post's graph in one update (the ingests' earlier word on its check and use gives way),
    then the rules run again; answers the building as ``/objects`` lists it, its new victim probability
    included."""
    from ...command_post import state_building

    if not _ID.fullmatch(id) or any(part in (".", "..") for part in id.split("/")):
        raise HTTPException(400, f"{id!r} is not an object id: letters, digits, '._~-' and '/' between them")
    return await run_in_threadpool(state_building, kb, f"{DATA}{id}", checked=state.checked, use=state.use,
                                   live_victims=state.live_victims)


@router.get("/building-uses")
async def building_uses(kb: KnowledgeBase = Depends(get_kb)) -> list[dict]:
    """The uses a building may be given (``PATCH /objects/{id}``): each class's local name and label."""
    from ...command_post import building_uses as uses

    return await run_in_threadpool(uses, kb)


@router.get("/relations", response_model=list[ObjectRelation], responses=problems(400, 422))
async def relations(subject: str = Query(..., description="the IRI of an object, cell or robot"),
                    kb: KnowledgeBase = Depends(get_kb)) -> list[ObjectRelation]:
    """The stored RCC8 relations of ``subject``, with their graphs; DC is implied where none is stored."""
    return [ObjectRelation(**r) for r in await run_in_threadpool(objects.relations_of, kb, subject)]


@router.get("/space", response_model=SpaceAt, responses=problems(400, 422))
async def space(x: float | None = None, y: float | None = None, z: float | None = None,
                size: str | None = Query(None, description="length,width,height in metres of a robot box standing "
                                                           "on the point", examples=["0.8,0.6,0.5"]),
                robot: str | None = Query(None, description="a robot of the knowledge base: its footprint and "
                                                            "sss:robotHeight, at x, y, z or where its latest scan "
                                                            "put it"),
                kb: KnowledgeBase = Depends(get_kb)) -> SpaceAt:
    """The status of the space cells at the point (one per scan that saw it, latest first), the nearest
    dangerous and attention-needed cells, and the RCC8 relations of a robot box of ``size`` (or of
    ``robot``) placed there; ``sss space``."""
    given = [v for v in (x, y, z) if v is not None]
    if len(given) not in (0, 3):
        raise HTTPException(400, "give all of x, y and z, or none of them with a robot")
    found = await run_in_threadpool(objects.space_around, kb, at=given or None, size=_numbers(size, 3, "size"),
                                    robot=robot)
    return SpaceAt.model_validate(found)

"""The simulator on the knowledge base: the site's boxes as regions, a robot moving along a planned path
or waypoints, the contact events stored as timestamped facts in the run's own graph, and hypotheses
tried on a copy of the site.

A run's graph (``https://w3id.org/sss/graph/simulation/ID``) holds an ``sss:SimulationRun`` and one
``sss:ContactEvent`` per transition: its actor, the region, the relations before and after, the phase
(begin, persist, end), its ``sss:eventTime`` and seconds from the start. It is written in one
transaction, with the ingest's provenance record, and never touches the scans' or the site's graphs.

A hypothesis ("if building B collapses into a heap 5 m high, is the path from S to G still open?")
reads the site, lets B fall in the physics engine (:mod:`.debris`), and moves the robot along the path
it has now among the blocks: the first block higher than the robot's step that its box begins to touch
closes the path. The same debris then blocks a copy of the terrain grid, and the planner looks for
another way. Nothing of it is written: the knowledge base is as it was.
"""

from __future__ import annotations

import datetime as dt
import uuid
from dataclasses import replace

import numpy as np

from ..spatial_relations import EPS, Region
from ..vocab import DATA, GRAPH_BASE, SPARQL_PREFIXES, SSS
from .motion import Actor, SimulationResult, simulate

SIMULATION_GRAPH_BASE = GRAPH_BASE + "simulation/"
DEFAULT_SIZE = (0.5, 0.5, 0.5)   # a robot the knowledge base gives no box: a half-metre cube


def site_regions(kb, *, scan: str | None = None) -> list[Region]:
    """The site's objects (their latest boxes) and the space cells of the latest scan (or of ``scan``).

    Parameters
    ----------
    kb : KnowledgeBase
    scan : str, optional
        The scan whose cells are taken.

    Returns
    -------
    list of Region
        Kind ``object`` or ``cell``.

    Examples
    --------
    >>> from sss_kb.demo import load_demo_scene
    >>> from sss_kb.store import KnowledgeBase
    >>> kb = KnowledgeBase()
    >>> _ = load_demo_scene(kb)
    >>> sorted({r.kind for r in site_regions(kb)})
    ['cell', 'object']
    """
    from ..mapping import iri
    from ..objects import latest_cell_scan, list_objects

    regions = [Region(o["iri"], "object", tuple(o["bbox_min"]), tuple(o["bbox_max"])) for o in list_objects(kb)]
    scan = scan or latest_cell_scan(kb)
    only = f"?c sss:extractedFrom {iri(scan)} ." if scan else ""
    for r in kb.query(SPARQL_PREFIXES + f"""SELECT ?c ?x0 ?y0 ?z0 ?x1 ?y1 ?z1 WHERE {{ ?c a sss:SpaceCell . {only}
            ?c sss:hasBoundingBox [ sss:minX ?x0 ; sss:minY ?y0 ; sss:minZ ?z0 ; sss:maxX ?x1 ; sss:maxY ?y1 ;
                                    sss:maxZ ?z1 ] }}"""):
        regions.append(Region(r["c"].value, "cell", tuple(float(r[k].value) for k in ("x0", "y0", "z0")),
                              tuple(float(r[k].value) for k in ("x1", "y1", "z1"))))
    return regions


def robot_size(kb, robot: str | None, limits=None) -> tuple[float, float, float]:
    """The robot's box (length, width, height): its footprint and ``sss:robotHeight``, else the planner's
    footprint with a 0.5 m height, else a half-metre cube."""
    from ..objects import robot_dimensions

    size = robot_dimensions(kb, robot) if robot else None
    if size is not None:
        return tuple(size)
    if limits is not None and limits.length > 0 and limits.width > 0:
        return (limits.length, limits.width, DEFAULT_SIZE[2])
    return DEFAULT_SIZE


def ground_path(terrain, xy: np.ndarray) -> np.ndarray:
    """The path's points on the ground: each x, y with the terrain's height there (the nearest known
    height along the path where a cell has none)."""
    cells = np.array([terrain.cell_of(p) for p in xy])
    z = terrain.height[cells[:, 0], cells[:, 1]]
    known = np.isfinite(z)
    if not known.any():
        raise ValueError("the terrain has no ground height along the path")
    z = np.interp(np.arange(len(z)), np.flatnonzero(known), z[known])
    return np.c_[xy, z]


def store_run(kb, result: SimulationResult, actors: list[Actor], *, start: str | None = None) -> str:
    """Write a run's contact events into their own graph, in one transaction; the graph's IRI.

    Parameters
    ----------
    kb : KnowledgeBase
    result : SimulationResult
    actors : list of Actor
        The run's actors (the virtual ones are typed ``sss:VirtualShape``).
    start : str, optional
        xsd:dateTime of the run's time 0 (default now).

    Returns
    -------
    graph : str

    Examples
    --------
    >>> from sss_kb.store import KnowledgeBase
    >>> cell = Region("urn:x:cell", "cell", (5.0, -5.0, 0.0), (15.0, 5.0, 10.0))
    >>> probe = Actor("urn:x:probe", (1.0, 1.0, 1.0), np.array([[0.0, 0, 4], [20.0, 0, 4]]), virtual=True)
    >>> kb = KnowledgeBase()
    >>> graph = store_run(kb, simulate([probe], [cell]), [probe], start="2026-01-01T10:00:00Z")
    >>> [r[0].value for r in kb.query("SELECT ?after WHERE { GRAPH ?g { ?e <https://w3id.org/sss/ontology#"
    ...                               "relationAfter> ?after ; <https://w3id.org/sss/ontology#simulationTime> ?t"
    ...                               " } } ORDER BY ?t")][:4]
    ['EC', 'PO', 'TPP', 'NTPP']
    """
    from ..mapping import _Writer, iri, literal

    ident = uuid.uuid4().hex[:16]
    graph = SIMULATION_GRAPH_BASE + ident
    run = f"<{DATA}simulation/{ident}>"
    t0 = _parse_time(start) if start else dt.datetime.now(dt.UTC).replace(microsecond=0)
    w = _Writer(graph)
    s = {name: f"<{SSS}{name}>" for name in ("SimulationRun", "ContactEvent", "VirtualShape", "inSimulation",
                                              "eventActor", "contactWith", "relationBefore", "relationAfter",
                                              "contactPhase", "eventTime", "simulationTime", "simulationStep")}
    xsd = "http://www.w3.org/2001/XMLSchema#"
    w.individual(run, s["SimulationRun"])
    w.add(run, "<http://www.w3.org/ns/prov#startedAtTime>", literal(t0.isoformat(), f"<{xsd}dateTime>"))
    w.add(run, s["simulationStep"], literal(repr(float(result.step_m)), f"<{xsd}double>"))
    for actor in actors:
        if actor.virtual:
            w.individual(iri(actor.iri), s["VirtualShape"])
    for k, e in enumerate(result.events):
        node = f"<{DATA}simulation/{ident}/event-{k}>"
        w.individual(node, s["ContactEvent"])
        w.add(node, s["inSimulation"], run)
        w.add(node, s["eventActor"], iri(e.actor))
        w.add(node, s["contactWith"], iri(e.region))
        w.add(node, s["relationBefore"], literal(e.before))
        w.add(node, s["relationAfter"], literal(e.after))
        w.add(node, s["contactPhase"], literal(e.phase))
        when = t0 + dt.timedelta(seconds=e.time_s)
        w.add(node, s["eventTime"], literal(when.isoformat(timespec="milliseconds"), f"<{xsd}dateTime>"))
        w.add(node, s["simulationTime"], literal(repr(float(e.time_s)), f"<{xsd}double>"))
    kb.ingest_lines(w.lines, source=run[1:-1], graph=graph)
    return graph


def _parse_time(text: str) -> dt.datetime:
    try:
        value = dt.datetime.fromisoformat(text.replace("Z", "+00:00"))
    except ValueError:
        raise ValueError(f"{text!r} is not an ISO 8601 time such as 2026-01-01T10:00:00Z") from None
    return value if value.tzinfo else value.replace(tzinfo=dt.UTC)


def simulate_on_site(kb, *, robot: str | None = None, start=None, goal=None, waypoints=None, size=None,
                     speed: float = 1.0, step: float = 0.25, eps: float = EPS, method: str = "diffusion",
                     max_slope_deg: float | None = None, virtual: bool = False, store: bool = True,
                     start_time: str | None = None) -> dict:
    """Move a robot (or a virtual box) through the site and record its contact events.

    Parameters
    ----------
    kb : KnowledgeBase
    robot : str, optional
        IRI of a robot of the knowledge base: its box, and its limits for the planner.
    start, goal : (2,) floats, optional
        Plan the path between them on the site's terrain (:func:`~sss_kb.planning.plan_on_site`), the
        box on the ground along it.
    waypoints : (k, 3) floats, optional
        The path itself instead, the box's bottom centre (a UAV's flight).
    size : (3,) floats, optional
        The box, over the robot's.
    speed, step, eps
        As :func:`~sss_kb.simulation.motion.simulate` and :class:`~sss_kb.simulation.motion.Actor`.
    method, max_slope_deg
        The planner and a slope limit, as :func:`~sss_kb.planning.plan_on_site`.
    virtual : bool, optional
        The box is a virtual shape, not the robot.
    store : bool, optional
        Write the events into the run's graph (:func:`store_run`).
    start_time : str, optional
        The run's time 0, xsd:dateTime (default now).

    Returns
    -------
    run : dict
        ``graph`` (None unless stored), ``actor``, ``size``, ``path`` (GeoJSON LineString, x, y, z),
        ``steps``, ``duration_s``, ``events`` and ``jumps`` (each ``time_s``, ``region``, ``region_kind``,
        ``before``, ``after``, ``phase``, ``position``), ``params``.
    """
    from ..planning import plan_on_site, site_terrain

    if (waypoints is None) == (start is None or goal is None):
        raise ValueError("give either a start and a goal to plan between, or the waypoints")
    if waypoints is None:
        terrain = site_terrain(kb)
        planned = plan_on_site(kb, start, goal, robot=robot, max_slope_deg=max_slope_deg, method=method,
                               terrain=terrain)
        path = ground_path(terrain, planned.xy)
        limits = planned.robot
    else:
        path, limits = np.asarray(waypoints, dtype=float), None
        if path.ndim != 2 or path.shape[1] != 3:
            raise ValueError(f"waypoints are x, y, z points, got shape {path.shape}")
    box = tuple(size) if size is not None else robot_size(kb, robot, limits)
    actor = Actor(robot or f"{DATA}simulation/actor-{uuid.uuid4().hex[:8]}", box, path, speed=speed,
                  virtual=virtual or robot is None)
    result = simulate([actor], site_regions(kb), step=step, eps=eps)
    graph = store_run(kb, result, [actor], start=start_time) if store else None
    return {"graph": graph, "actor": actor.iri, "virtual": actor.virtual, "size": list(box),
            "path": {"type": "LineString", "coordinates": path.round(3).tolist()}, "steps": result.steps,
            "duration_s": round(result.duration_s, 3), "events": [_event(e) for e in result.events],
            "jumps": [_event(e) for e in result.jumps], "params": {**result.params, "speed_m_s": speed}}


def _event(e) -> dict:
    return {"time_s": e.time_s, "region": e.region, "region_kind": e.region_kind, "before": e.before,
            "after": e.after, "phase": e.phase, "position": list(e.position)}


def collapse_hypothesis(kb, building: str, *, start, goal, robot: str | None = None,
                        max_slope_deg: float | None = None, heap_height: float = 5.0, block: float = 1.5,
                        method: str = "diffusion", step: float = 0.25, seed: int = 0) -> dict:
    """If ``building`` collapses into a heap ``heap_height`` high, is the path from ``start`` to ``goal``
    still open? Tried on a copy of the site; the knowledge base is left as it is.

    Parameters
    ----------
    kb : KnowledgeBase
    building : str
        IRI of a building of the site.
    start, goal : (2,) floats
        The path's ends, site metres; the path is planned on the site as it is now.
    robot, max_slope_deg, method
        As :func:`~sss_kb.planning.plan_on_site`; the robot's step limit (default 0) decides which
        debris blocks it.
    heap_height, block, seed
        As :func:`~sss_kb.simulation.debris.collapse`.
    step : float, optional
        The simulator's step along the path, m.

    Returns
    -------
    answer : dict
        ``open`` (True, False, or None when there is no path even now), ``blocked_by`` (the building,
        when the debris closes the path), ``blocked_at`` (the robot's position at the first contact),
        ``blocking_block`` and ``time_s``; ``path`` (the path now, GeoJSON Feature), ``alternative``
        (a path around the debris on the terrain grid, each cell a block lies over closed, or the reason
        there is none), ``debris`` (blocks, height, extent,
        each block's box as min x, y, z, max x, y, z, whether at rest), ``hypothesis`` (what was assumed).
    """
    from extractors.terrain import OTHER

    from ..objects import list_objects
    from ..planning import NoPath, no_path_feature, plan_on_site, plan_path, site_terrain
    from ..store import KnowledgeBaseError
    from .debris import collapse

    objects = list_objects(kb)
    target = next((o for o in objects if o["iri"] == building), None)
    if target is None or target["kind"] != "building":
        raise KnowledgeBaseError(f"<{building}> is not a building of the site")
    hypothesis = {"building": building, "collapses_to_heap_m": heap_height}
    terrain = site_terrain(kb)
    try:
        now = plan_on_site(kb, start, goal, robot=robot, max_slope_deg=max_slope_deg, method=method, terrain=terrain)
    except NoPath as exc:
        return {"open": None, "reason": f"there is no path even now: {exc}", "hypothesis": hypothesis}
    lo, hi = np.array(target["bbox_min"]), np.array(target["bbox_max"])
    reach = 3 * heap_height + 10.0   # only buildings the rubble can reach hold it back
    obstacles = [(o["bbox_min"], o["bbox_max"]) for o in objects if o["kind"] == "building"
                 and o["iri"] != building and _box_gap(lo, hi, o) < reach]
    debris = collapse(lo, hi, heap_height=heap_height, block=block, obstacles=obstacles, seed=seed)
    limits = now.robot
    max_step = (limits.max_step if limits is not None and limits.max_step is not None else 0.0)
    path = ground_path(terrain, now.xy)
    actor = Actor(robot or f"{DATA}simulation/hypothesis-robot", robot_size(kb, robot, limits), path, virtual=False)
    blocks = [Region(f"{building}#debris-{k}", "debris", tuple(a), tuple(b))
              for k, (a, b) in enumerate(zip(debris.bbox_min.tolist(), debris.bbox_max.tolist(), strict=True))]
    tops = {r.iri: r.bbox_max[2] for r in blocks}
    result = simulate([actor], blocks, step=step)
    first = next((e for e in result.events if e.phase == "begin"
                  and tops[e.region] - e.position[2] > max_step + 1e-9), None)
    answer = {"open": first is None, "hypothesis": hypothesis, "path": now.geojson(),
              "debris": {"blocks": len(blocks), "height_m": round(debris.height_m, 3),
                         "extent": [np.round(v, 3).tolist() for v in debris.extent()],
                         "boxes": np.round(np.c_[debris.bbox_min, debris.bbox_max], 3).tolist(),
                         "at_rest": debris.at_rest,
                         "seconds": round(debris.seconds, 2), "params": debris.params}}
    if first is not None:
        answer.update(blocked_by=building, blocking_block=first.region, blocked_at=list(first.position),
                      time_s=first.time_s)
    blocked = replace(terrain, classes=terrain.classes.copy())
    for a, b in zip(debris.bbox_min, debris.bbox_max, strict=True):
        if b[2] - debris.ground_z <= max_step:
            continue
        i0, j0 = _clip_cell(blocked, a[:2])
        i1, j1 = _clip_cell(blocked, b[:2])
        blocked.classes[i0:i1 + 1, j0:j1 + 1] = OTHER
    try:
        around = plan_path(blocked, start, goal, limits, method=method)
        around.robot = limits
        answer["alternative"] = around.geojson()
    except NoPath as exc:
        answer["alternative"] = no_path_feature(str(exc), limits)
    return answer


def _box_gap(lo, hi, obj) -> float:
    o_lo, o_hi = np.asarray(obj["bbox_min"][:2]), np.asarray(obj["bbox_max"][:2])
    gap = np.maximum(0.0, np.maximum(o_lo - hi[:2], lo[:2] - o_hi))
    return float(np.hypot(*gap))


def _clip_cell(terrain, xy) -> tuple[int, int]:
    ny, nx = terrain.shape
    j = int(np.clip(np.floor((xy[0] - terrain.origin[0]) / terrain.cell), 0, nx - 1))
    i = int(np.clip(np.floor((xy[1] - terrain.origin[1]) / terrain.cell), 0, ny - 1))
    return i, j


__all__ = ["SIMULATION_GRAPH_BASE", "collapse_hypothesis", "ground_path", "robot_size", "simulate_on_site",
           "site_regions", "store_run"]

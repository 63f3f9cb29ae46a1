"""A path for a robot between two points of the site: the terrain grid, the robot's limits (from the
knowledge base), one of the two planners, and the answer in site coordinates, or the reason there is none."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from extractors.terrain import TERRAIN_CLASSES, TerrainGrid, mosaic

from .planners import NoPath, connected, diffusion_path, path_length, shortest_path
from .traversability import RobotLimits, passable_by_label, traversable

PLANNERS = {"diffusion": diffusion_path, "shortest": shortest_path}
# the multigrid solve's time and memory grow with the cells (bench/planning.py measures them)
MAX_DIFFUSION_CELLS = 4_000_000
SSS = "https://w3id.org/sss/ontology#"


@dataclass
class PlannedPath:
    """A path across the terrain grid.

    Attributes
    ----------
    method : str
        "diffusion" or "shortest".
    cells : (k, 2) int array
        The grid cells from start to goal, (row, column).
    xy : (k, 2) float array
        Their centres, site metres; the first and last are the start and goal given.
    length_m : float
        Length of the polyline through ``xy``.
    cost_m : float
        What the planners minimise: the length of the moves from cell centre to cell centre (a cell's
        edge straight, its diagonal across).
    climb_m : float
        Sum of the height gained along it (from the terrain's cell heights).
    """

    method: str
    cells: np.ndarray
    xy: np.ndarray
    length_m: float
    cost_m: float
    climb_m: float
    robot: RobotLimits | None = None

    def geojson(self) -> dict:
        """A GeoJSON Feature: the path as a LineString in site coordinates, with its length, cost and climb."""
        return {"type": "Feature", "geometry": {"type": "LineString", "coordinates": self.xy.round(3).tolist()},
                "properties": {"method": self.method, "length_m": round(self.length_m, 3),
                               "cost_m": round(self.cost_m, 3), "climb_m": round(self.climb_m, 3),
                               "cells": len(self.cells), "found": True, **robot_properties(self.robot)}}


def robot_properties(robot: RobotLimits | None) -> dict:
    """The limits a path was planned for, as its GeoJSON properties give them (none: by label alone)."""
    if robot is None:
        return {"robot": None}
    return {"robot": {"iri": robot.iri, "max_slope_deg": robot.max_slope_deg, "length_m": robot.length,
                      "width_m": robot.width, "max_step_m": robot.max_step, "max_roughness_m": robot.max_roughness}}


def no_path_feature(reason: str, robot: RobotLimits | None = None) -> dict:
    """The GeoJSON answer when there is no path: a Feature without geometry that gives the reason.

    Parameters
    ----------
    reason : str
        Why there is none (a :class:`NoPath` message).
    robot : RobotLimits, optional
        The limits the path was asked for.

    Returns
    -------
    feature : dict
        ``geometry`` None; ``properties`` with ``found`` False, ``reason`` and ``robot``.

    Examples
    --------
    >>> no_path_feature("the goal lies in a building cell")["properties"]["reason"]
    'the goal lies in a building cell'
    """
    return {"type": "Feature", "geometry": None,
            "properties": {"found": False, "reason": reason, **robot_properties(robot)}}


def plan_on_site(kb, start, goal, *, robot: str | None = None, max_slope_deg: float | None = None,
                 footprint: tuple[float, float] | None = None, max_step: float | None = None,
                 max_roughness: float | None = None, method: str = "diffusion", scan: str | None = None,
                 unknown_passable: bool = False, terrain: TerrainGrid | None = None) -> PlannedPath:
    """A path across the site's terrain as the knowledge base holds it, for a robot it knows or one described.

    Parameters
    ----------
    kb : KnowledgeBase
    start, goal : (2,) floats
        Site x, y, m.
    robot : str, optional
        IRI of a robot in the knowledge base: its ``sss:maxSlope`` and footprint.
    max_slope_deg : float, optional
        The maximum slope instead (or over the robot's); with neither, traversability is by label alone.
    footprint : (length, width), optional
        Over the robot's, m.
    max_step, max_roughness : float, optional
        Step height and roughness limits, m.
    method, unknown_passable
        As :func:`plan_path`.
    scan : str, optional
        Plan on this scan's terrain alone (:func:`site_terrain`).
    terrain : TerrainGrid, optional
        The site's terrain, when the caller has read it already (``scan`` is then not read again).

    Returns
    -------
    PlannedPath

    Raises
    ------
    NoPath
        With the reason.
    KnowledgeBaseError
        No terrain, an unknown robot, or a robot without a maximum slope.

    Examples
    --------
    >>> from extractors.model import SemanticModel
    >>> from extractors.terrain import terrain_grid
    >>> from sss_kb.ingest import ingest_model
    >>> from sss_kb.store import KnowledgeBase
    >>> xy = np.mgrid[0:20:0.25, 0:10:0.25].reshape(2, -1).T
    >>> model = SemanticModel(source="flat.las", terrain=terrain_grid(np.c_[xy, 0 * xy[:, 0]],
    ...                                                             np.full(len(xy), 2)).coverage())
    >>> with KnowledgeBase() as kb:
    ...     _ = ingest_model(kb, model, time="2026-01-01T10:00:00Z")
    ...     path = plan_on_site(kb, (0.5, 0.5), (19.5, 0.5), max_slope_deg=18, method="shortest")
    >>> path.length_m, path.robot.max_slope_deg
    (19.0, 18)
    """
    limits = robot_limits(kb, robot) if robot else None
    if limits is None and (max_slope_deg is not None or footprint or max_step is not None
                           or max_roughness is not None):
        limits = RobotLimits(max_slope_deg if max_slope_deg is not None else 90.0)
    if limits is not None:
        length, width = footprint if footprint else (limits.length, limits.width)
        limits = RobotLimits(max_slope_deg if max_slope_deg is not None else limits.max_slope_deg, length=length,
                             width=width, max_step=max_step if max_step is not None else limits.max_step,
                             max_roughness=max_roughness if max_roughness is not None else limits.max_roughness,
                             iri=limits.iri)
    terrain = site_terrain(kb, scan=scan) if terrain is None else terrain
    try:
        found = plan_path(terrain, start, goal, limits, method=method, unknown_passable=unknown_passable)
    except NoPath as exc:
        exc.robot = limits
        raise
    found.robot = limits
    return found


def site_terrain(kb, *, scan: str | None = None) -> TerrainGrid:
    """The site's terrain as the knowledge base holds it: every scan's terrain grid, the latest on top.

    Parameters
    ----------
    kb : KnowledgeBase
    scan : str, optional
        The IRI of one scan, whose grid alone is taken.

    Returns
    -------
    TerrainGrid
        The :func:`~extractors.terrain.mosaic` of the grids with the latest scan's cell size (a scan
        extracted with another cell is left out).

    Raises
    ------
    KnowledgeBaseError
        When no scan (or not ``scan``) has a terrain grid.

    Examples
    --------
    >>> from sss_kb.store import KnowledgeBase
    >>> try:
    ...     site_terrain(KnowledgeBase())
    ... except ValueError as exc:
    ...     print(exc)
    the knowledge base holds no terrain grid: ingest a scan extracted with the terrain stage
    """
    from ..mapping import iri
    from ..store import KnowledgeBaseError
    from ..vocab import SPARQL_PREFIXES

    try:
        only = f"VALUES ?scan {{ {iri(scan)} }}" if scan else ""
    except ValueError as exc:
        raise KnowledgeBaseError(str(exc)) from None
    rows = kb.query(SPARQL_PREFIXES + f"""SELECT ?coverage WHERE {{ {only}
        ?grid a sss:TerrainGrid ; sss:extractedFrom ?scan ; sss:terrainCoverage ?coverage .
        OPTIONAL {{ ?scan sss:scanTime ?time }} }} ORDER BY ?time ?scan""")
    grids = [TerrainGrid.from_coverage(json.loads(r[0].value)) for r in rows]
    if not grids:
        raise KnowledgeBaseError(f"<{scan}> has no terrain grid" if scan else
                         "the knowledge base holds no terrain grid: ingest a scan extracted with the terrain stage")
    return mosaic([g for g in grids if abs(g.cell - grids[-1].cell) < 1e-9])


def robot_limits(kb, iri: str) -> RobotLimits:
    """The limits of the robot ``iri`` as the knowledge base states them (``sss:maxSlope``, its footprint).

    Parameters
    ----------
    kb : KnowledgeBase
    iri : str
        The robot.

    Returns
    -------
    RobotLimits
        ValueError when the knowledge base does not know the robot, or gives it no maximum slope.

    Examples
    --------
    >>> from sss_kb.store import KnowledgeBase
    >>> with KnowledgeBase() as kb:
    ...     kb.update("INSERT DATA { <urn:ugv> a <https://w3id.org/sss/ontology#UGV> ; "
    ...               "<https://w3id.org/sss/ontology#maxSlope> 18.0 }")
    ...     robot_limits(kb, "urn:ugv").max_slope_deg
    18.0
    """
    from ..mapping import iri as checked_iri
    from ..store import KnowledgeBaseError

    try:
        node = checked_iri(iri)
    except ValueError as exc:
        raise KnowledgeBaseError(str(exc)) from None
    rows = list(kb.query(f"""PREFIX sss: <{SSS}>
        SELECT ?slope ?length ?width WHERE {{
          {node} a ?type . OPTIONAL {{ {node} sss:maxSlope ?slope }}
          OPTIONAL {{ {node} sss:hasFootprint ?f . ?f sss:footprintLength ?length ; sss:footprintWidth ?width }}
        }} LIMIT 1"""))
    if not rows:
        raise KnowledgeBaseError(f"the knowledge base knows no robot <{iri}>")
    slope, length, width = (None if v is None else float(v.value) for v in rows[0])
    if slope is None:
        raise KnowledgeBaseError(f"<{iri}> has no sss:maxSlope: give the robot's maximum slope")
    return RobotLimits(max_slope_deg=slope, length=length or 0.0, width=width or 0.0, iri=iri)


def plan_path(terrain: TerrainGrid, start, goal, robot: RobotLimits | None = None, *, method: str = "diffusion",
              unknown_passable: bool = False) -> PlannedPath:
    """The path from ``start`` to ``goal`` (site x, y in metres) that ``robot`` can drive.

    Parameters
    ----------
    terrain : TerrainGrid
    start, goal : (2,) floats
    robot : RobotLimits, optional
        Without one, traversability is by label alone.
    method : str, optional
        "diffusion" (the paper's harmonic potential field) or "shortest" (Dijkstra).
    unknown_passable : bool, optional
        Let the robot into cells no point fell in.

    Returns
    -------
    PlannedPath

    Raises
    ------
    NoPath
        With the reason: an end off the grid, in a cell of some class, too steep for the robot, or no
        traversable way between them.

    Examples
    --------
    >>> from extractors.terrain import terrain_grid
    >>> xy = np.mgrid[0:10:0.25, 0:10:0.25].reshape(2, -1).T
    >>> t = terrain_grid(np.c_[xy, np.zeros(len(xy))], np.full(len(xy), 2))
    >>> p = plan_path(t, (0.5, 0.5), (9.5, 0.5), RobotLimits(18), method="shortest")
    >>> round(p.length_m, 3), p.geojson()["geometry"]["type"]
    (9.0, 'LineString')
    >>> plan_path(t, (0.5, 0.5), (9.5, 0.5), RobotLimits(18)).length_m >= 9.0   # the diffusion path
    True
    """
    if method not in PLANNERS:
        raise ValueError(f"unknown planner {method!r}; expected one of {', '.join(PLANNERS)}")
    if method == "diffusion" and terrain.classes.size > MAX_DIFFUSION_CELLS:
        raise ValueError(f"a terrain of {terrain.classes.size:,} cells is more than the diffusion method takes "
                         f"({MAX_DIFFUSION_CELLS:,}): use the shortest-path planner, or extract with a larger "
                         f"terrain cell")
    try:
        s, g = terrain.cell_of(start), terrain.cell_of(goal)
    except ValueError as exc:
        raise NoPath(str(exc)) from None
    free = traversable(terrain, robot, unknown_passable=unknown_passable)
    by_label = passable_by_label(terrain, unknown_passable=unknown_passable)
    for name, cell in (("start", s), ("goal", g)):
        if not by_label[cell]:
            what = TERRAIN_CLASSES[terrain.classes[cell]]
            raise NoPath(f"the {name} lies in {'an' if what[0] in 'aeiou' else 'a'} {what} cell")
        if not free[cell]:
            slope = terrain.slope_deg[cell]
            why = (f"its slope is {slope:.0f} degrees" if robot and slope > robot.max_slope_deg
                   else "it is within the robot's footprint of an obstacle or too steep a cell")
            raise NoPath(f"the {name} lies in a cell the robot cannot enter: {why}")
    if not connected(free, s, g):
        if robot is not None and connected(by_label, s, g):
            raise NoPath(f"no slope under {robot.max_slope_deg:g} degrees connects the start and the goal"
                         + (" (with the robot's footprint)" if robot.radius else ""))
        raise NoPath("no ground cells connect the start and the goal")
    cells = PLANNERS[method](free, s, g)
    xy = np.array([terrain.centre(i, j) for i, j in cells])
    xy[0], xy[-1] = start[:2], goal[:2]
    z = terrain.height[cells[:, 0], cells[:, 1]]
    rise = np.diff(z)
    return PlannedPath(method=method, cells=cells, xy=xy,
                       length_m=float(np.hypot(*np.diff(xy, axis=0).T).sum()) if len(xy) > 1 else 0.0,
                       cost_m=path_length(cells) * terrain.cell, climb_m=float(np.nansum(np.clip(rise, 0, None))))


__all__ = ["PLANNERS", "PlannedPath", "no_path_feature", "plan_on_site", "plan_path", "robot_limits",
           "site_terrain"]

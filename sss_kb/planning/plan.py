"""A path for a robot between two points of the site: the terrain grid, the robot's limits (from the
knowledge base), one of the two planners, and the answer in site coordinates, or the reason there is none."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from extractors.terrain import TERRAIN_CLASSES, TerrainGrid

from .planners import NoPath, connected, diffusion_path, shortest_path
from .traversability import RobotLimits, passable_by_label, traversable

PLANNERS = {"diffusion": diffusion_path, "shortest": shortest_path}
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
    climb_m : float
        Sum of the height gained along it (from the terrain's cell heights).
    """

    method: str
    cells: np.ndarray
    xy: np.ndarray
    length_m: float
    climb_m: float

    def geojson(self) -> dict:
        """A GeoJSON Feature: the path as a LineString in site coordinates, with its length and climb."""
        return {"type": "Feature", "geometry": {"type": "LineString", "coordinates": self.xy.round(3).tolist()},
                "properties": {"method": self.method, "length_m": round(self.length_m, 3),
                               "climb_m": round(self.climb_m, 3), "cells": len(self.cells)}}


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
    rows = list(kb.query(f"""PREFIX sss: <{SSS}>
        SELECT ?slope ?length ?width WHERE {{
          <{iri}> a ?type . OPTIONAL {{ <{iri}> sss:maxSlope ?slope }}
          OPTIONAL {{ <{iri}> sss:hasFootprint ?f . ?f sss:footprintLength ?length ; sss:footprintWidth ?width }}
        }} LIMIT 1"""))
    if not rows:
        raise ValueError(f"the knowledge base knows no robot <{iri}>")
    slope, length, width = (None if v is None else float(v.value) for v in rows[0])
    if slope is None:
        raise ValueError(f"<{iri}> has no sss:maxSlope: give the robot's maximum slope")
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
    try:
        s, g = terrain.cell_of(start), terrain.cell_of(goal)
    except ValueError as exc:
        raise NoPath(str(exc)) from None
    free = traversable(terrain, robot, unknown_passable=unknown_passable)
    by_label = passable_by_label(terrain, unknown_passable=unknown_passable)
    for name, cell in (("start", s), ("goal", g)):
        if not by_label[cell]:
            raise NoPath(f"the {name} lies in a {TERRAIN_CLASSES[terrain.classes[cell]]} cell")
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
                       climb_m=float(np.nansum(np.clip(rise, 0, None))))


__all__ = ["PLANNERS", "PlannedPath", "plan_path", "robot_limits"]

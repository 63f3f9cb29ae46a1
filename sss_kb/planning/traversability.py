"""Where a ground robot can drive: the terrain grid (:mod:`extractors.terrain`) against the robot's limits.

A cell is traversable when

- **by label**: its class is ground (building, vegetation and other block it, the paper's pessimistic
  choice; an unknown cell blocks it unless ``unknown_passable``), and
- **by the robot**: its slope is at most the robot's maximum slope, and, when the robot gives them, its
  step to a neighbour and its roughness are within the robot's step height and roughness (grid_map's
  slope, step and roughness filters). A ground cell whose slope cannot be measured (too few ground
  points around it) blocks it too.

The robot's footprint then inflates every blocked cell by the footprint's half diagonal, so that the
robot's centre may go wherever the map says traversable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from extractors.terrain import GROUND, UNKNOWN, TerrainGrid


@dataclass(frozen=True)
class RobotLimits:
    """What a ground robot can cross.

    Parameters
    ----------
    max_slope_deg : float
        Steepest slope it climbs, degrees (``sss:maxSlope``).
    length, width : float, optional
        Its footprint, m (``sss:footprintLength``, ``sss:footprintWidth``); 0: a point.
    max_step : float or None, optional
        Highest step between neighbouring cells it climbs, m; None: not checked.
    max_roughness : float or None, optional
        Roughest ground it drives on (RMS from the local plane), m; None: not checked.
    iri : str or None, optional
        The robot in the knowledge base, when it came from there.
    """

    max_slope_deg: float
    length: float = 0.0
    width: float = 0.0
    max_step: float | None = None
    max_roughness: float | None = None
    iri: str | None = None

    def __post_init__(self):
        if not 0 < self.max_slope_deg <= 90:
            raise ValueError(f"a maximum slope is in degrees, above 0 and at most 90; got {self.max_slope_deg}")
        for name in ("length", "width"):
            if getattr(self, name) < 0:
                raise ValueError(f"footprint {name} must not be negative, got {getattr(self, name)}")

    @property
    def radius(self) -> float:
        """Half the footprint's diagonal, m: how far the obstacles grow."""
        return 0.5 * math.hypot(self.length, self.width)


def passable_by_label(terrain: TerrainGrid, *, unknown_passable: bool = False) -> np.ndarray:
    """Ground cells (and unknown ones, when ``unknown_passable``): the paper's traversability by label."""
    ok = terrain.classes == GROUND
    if unknown_passable:
        ok |= terrain.classes == UNKNOWN
    return ok


def passable_by_robot(terrain: TerrainGrid, robot: RobotLimits) -> np.ndarray:
    """Cells whose slope (and step and roughness, where the robot gives them) the robot can cross."""
    with np.errstate(invalid="ignore"):
        ok = terrain.slope_deg <= robot.max_slope_deg
        if robot.max_step is not None:
            ok &= ~(terrain.step > robot.max_step)
        if robot.max_roughness is not None:
            ok &= ~(terrain.roughness > robot.max_roughness)
    return ok


def traversable(terrain: TerrainGrid, robot: RobotLimits | None = None, *, by_label: bool = True,
                unknown_passable: bool = False) -> np.ndarray:
    """The traversability map: True where the robot's centre may go.

    Parameters
    ----------
    terrain : TerrainGrid
    robot : RobotLimits, optional
        Without one, the map is by label alone.
    by_label : bool, optional
        Block building, vegetation and other cells (and unknown ones).
    unknown_passable : bool, optional
        Let the robot into cells no point fell in.

    Returns
    -------
    (ny, nx) bool array

    Examples
    --------
    >>> import numpy as np
    >>> from extractors.terrain import terrain_grid
    >>> xy = np.mgrid[0:20:0.25, 0:10:0.25].reshape(2, -1).T
    >>> hill = np.c_[xy, np.where(xy[:, 0] > 10, 0.7 * (xy[:, 0] - 10), 0)]   # 35 degrees past x = 10
    >>> t = terrain_grid(hill, np.full(len(hill), 2))
    >>> [int(traversable(t, RobotLimits(s)).sum()) for s in (12, 45)]
    [100, 200]
    """
    ok = np.ones(terrain.shape, dtype=bool)
    if by_label:
        ok &= passable_by_label(terrain, unknown_passable=unknown_passable)
    if robot is not None:
        slope_ok = passable_by_robot(terrain, robot)
        if unknown_passable:
            slope_ok |= terrain.classes == UNKNOWN
        ok &= slope_ok
        cells = robot.radius / terrain.cell
        if cells > 0:
            r = int(math.ceil(cells))
            yy, xx = np.mgrid[-r:r + 1, -r:r + 1]
            disk = np.hypot(yy, xx) <= cells + 1e-9
            ok &= ~ndimage.binary_dilation(~ok, structure=disk, border_value=0)
    return ok

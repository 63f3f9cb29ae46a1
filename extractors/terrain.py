"""The terrain a ground robot drives on: a 2D grid of the ground's height, slope and roughness, and what
stands on each cell.

Per ``cell`` (m) of the horizontal grid:

- **height**: the median height of the cell's ground points;
- **slope**: the steepest slope (degrees) of the least-squares plane through the ground points of the
  cell and its eight neighbours, so that a cell with few points still gets a slope from its
  surroundings (the plane fit of grid_map's slope filter, on a 3 x 3 cell window);
- **roughness**: the RMS distance (m) of the cell's own ground points from that plane;
- **step**: the largest height difference (m) to a neighbouring cell with ground;
- **class**: the area class that stands on the cell. Ground when every point in the cell is ground;
  otherwise building, vegetation or other, whichever holds the most of the cell's points that are not
  ground. Any such point blocks the cell: the paper's pessimistic choice, under which a crown over a road
  closes the road. A cell with no point at all is unknown.

Arrays in, arrays out; :mod:`sss_kb.planning` turns them into a traversability map for a given robot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .pointcloud import ASPRS_BUILDING, ASPRS_GROUND, ASPRS_OTHER, ASPRS_VEGETATION

GROUND, BUILDING, VEGETATION, OTHER, UNKNOWN = 0, 1, 2, 3, 4
TERRAIN_CLASSES = ("ground", "building", "vegetation", "other", "unknown")
_CLASS_OF_CODE = {ASPRS_GROUND: GROUND, ASPRS_BUILDING: BUILDING, ASPRS_VEGETATION: VEGETATION,
                  ASPRS_OTHER: OTHER}
MAX_CELLS = 25_000_000   # a 5 km x 5 km site at 1 m


@dataclass
class TerrainGrid:
    """The terrain on a horizontal grid; row ``i`` is y, column ``j`` is x.

    Attributes
    ----------
    origin : (2,) float array
        The (x, y) of the grid's lower-left corner, m.
    cell : float
        Edge of a cell, m.
    height, slope_deg, roughness, step : (ny, nx) float arrays
        See the module; NaN where the cell (or, for the slope, its window) holds too few ground points.
    classes : (ny, nx) int8 array
        :data:`TERRAIN_CLASSES` index of each cell.
    ground_points : (ny, nx) int array
        Ground points in each cell.
    """

    origin: np.ndarray
    cell: float
    height: np.ndarray
    slope_deg: np.ndarray
    roughness: np.ndarray
    step: np.ndarray
    classes: np.ndarray
    ground_points: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return self.classes.shape

    def cell_of(self, xy) -> tuple[int, int]:
        """The (row, column) of the cell holding the point ``xy``; ValueError when it is off the grid."""
        x, y = float(xy[0]), float(xy[1])
        j, i = int(np.floor((x - self.origin[0]) / self.cell)), int(np.floor((y - self.origin[1]) / self.cell))
        if not (0 <= i < self.shape[0] and 0 <= j < self.shape[1]):
            ny, nx = self.shape
            x1, y1 = self.origin + self.cell * np.array([nx, ny])
            raise ValueError(f"({x:g}, {y:g}) lies off the terrain grid, which spans x {self.origin[0]:g} to {x1:g} "
                             f"and y {self.origin[1]:g} to {y1:g}")
        return i, j

    def centre(self, i: int, j: int) -> np.ndarray:
        """The (x, y) of the centre of cell (``i``, ``j``)."""
        return self.origin + self.cell * (np.array([j, i], float) + 0.5)


def terrain_grid(xyz: np.ndarray, codes: np.ndarray, *, cell: float = 1.0, min_points: int = 3) -> TerrainGrid:
    """The terrain grid of labelled points.

    Parameters
    ----------
    xyz : (N, 3) float array
        Point coordinates, m.
    codes : (N,) int array
        Each point's ASPRS code (2 ground, 6 building, 5 vegetation, 1 other), as the area stage gives.
    cell : float, optional
        Edge of a grid cell, m.
    min_points : int, optional
        Fewest ground points a cell needs for a height, and its 3 x 3 window for a slope.

    Returns
    -------
    TerrainGrid

    Examples
    --------
    >>> xy = np.mgrid[0:10:0.25, 0:10:0.25].reshape(2, -1).T
    >>> ramp = np.c_[xy, 0.5 * xy[:, 0]]               # rises 1 m in 2 m along x: 26.6 degrees
    >>> t = terrain_grid(ramp, np.full(len(ramp), 2))
    >>> round(float(np.nanmedian(t.slope_deg)), 1), t.shape
    (26.6, (10, 10))
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    codes = np.asarray(codes)
    if xyz.ndim != 2 or xyz.shape[1] != 3 or len(xyz) != len(codes):
        raise ValueError(f"terrain needs (N, 3) points and N codes, got {xyz.shape} and {codes.shape}")
    if not cell > 0:
        raise ValueError(f"terrain cell must be positive, got {cell}")
    if not len(xyz):
        raise ValueError("terrain needs points: the cloud is empty")
    origin = np.floor(xyz[:, :2].min(axis=0) / cell) * cell
    ij = np.floor((xyz[:, :2] - origin) / cell).astype(np.int64)
    nx, ny = ij.max(axis=0) + 1
    if nx * ny > MAX_CELLS:
        raise ValueError(f"a terrain grid of {nx} x {ny} cells of {cell:g} m is too large; use a larger cell")
    flat = ij[:, 1] * nx + ij[:, 0]
    n_cells = int(nx * ny)

    is_ground = codes == ASPRS_GROUND
    classes = _cell_classes(flat, codes, is_ground, n_cells).reshape(ny, nx)

    g = xyz[is_ground]
    gf = flat[is_ground]
    count = np.bincount(gf, minlength=n_cells).reshape(ny, nx)
    height = np.full(n_cells, np.nan)
    if len(g):
        key = np.lexsort((g[:, 2], gf))   # by cell, then by height: the median is the middle of each run
        cells, zs = gf[key], g[key, 2]
        starts = np.searchsorted(cells, np.arange(n_cells))
        ends = np.searchsorted(cells, np.arange(n_cells), side="right")
        has = ends > starts
        mid_lo = (starts + (ends - starts - 1) // 2)[has]
        mid_hi = (starts + (ends - starts) // 2)[has]
        height[has] = 0.5 * (zs[mid_lo] + zs[mid_hi])
    height = height.reshape(ny, nx)
    height[count < min_points] = np.nan

    slope, rough = _plane_fit(g, gf, origin, cell, ny, nx, min_points)
    step = _steps(height)
    return TerrainGrid(origin=origin, cell=float(cell), height=height, slope_deg=slope, roughness=rough, step=step,
                       classes=classes.astype(np.int8), ground_points=count)


def _cell_classes(flat, codes, is_ground, n_cells):
    """Ground where every point of the cell is ground, else the most common class of its other points;
    unknown without points."""
    classes = np.full(n_cells, UNKNOWN, dtype=np.int64)
    occupied = np.bincount(flat, minlength=n_cells) > 0
    classes[occupied] = GROUND
    others = ~is_ground
    if others.any():
        lut = np.full(256, OTHER, dtype=np.int64)   # an ASPRS code the area stage does not give counts as other
        for code, k in _CLASS_OF_CODE.items():
            lut[code] = k
        votes = np.zeros((n_cells, 3), dtype=np.int64)   # building, vegetation, other
        np.add.at(votes, (flat[others], lut[codes[others].astype(np.int64) & 255] - 1), 1)
        blocked = votes.sum(axis=1) > 0
        classes[blocked] = votes[blocked].argmax(axis=1) + 1
    return classes


def _plane_fit(g, gf, origin, cell, ny, nx, min_points):
    """Slope (degrees) of the plane through each 3 x 3 window's ground points, and the RMS distance of the
    cell's own points from it. Sums of moments, centred on each cell, so that one solve per cell suffices."""
    n_cells = ny * nx
    if not len(g):
        return np.full((ny, nx), np.nan), np.full((ny, nx), np.nan)
    # coordinates relative to the centre of each point's own cell, so that the window's sums shift exactly
    jj, ii = gf % nx, gf // nx
    u = g[:, 0] - (origin[0] + (jj + 0.5) * cell)
    v = g[:, 1] - (origin[1] + (ii + 0.5) * cell)
    w = g[:, 2]
    sums = {name: np.bincount(gf, weights=val, minlength=n_cells).reshape(ny, nx)
            for name, val in (("n", np.ones_like(u)), ("u", u), ("v", v), ("w", w), ("uu", u * u), ("vv", v * v),
                              ("uv", u * v), ("uw", u * w), ("vw", v * w))}
    # a neighbour's point at offset (du, dv) from its own centre lies at (du + a, dv + b) from ours
    win = {k: np.zeros((ny, nx)) for k in sums}
    padded = {k: np.pad(s, 1) for k, s in sums.items()}
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            a, b = dj * cell, di * cell
            s = {k: p[1 + di:1 + di + ny, 1 + dj:1 + dj + nx] for k, p in padded.items()}
            win["n"] += s["n"]
            win["u"] += s["u"] + a * s["n"]
            win["v"] += s["v"] + b * s["n"]
            win["w"] += s["w"]
            win["uu"] += s["uu"] + 2 * a * s["u"] + a * a * s["n"]
            win["vv"] += s["vv"] + 2 * b * s["v"] + b * b * s["n"]
            win["uv"] += s["uv"] + a * s["v"] + b * s["u"] + a * b * s["n"]
            win["uw"] += s["uw"] + a * s["w"]
            win["vw"] += s["vw"] + b * s["w"]
    ok = win["n"] >= max(min_points, 3)
    m = np.stack([np.stack([win["uu"], win["uv"], win["u"]], -1),
                  np.stack([win["uv"], win["vv"], win["v"]], -1),
                  np.stack([win["u"], win["v"], win["n"]], -1)], -2)[ok]
    r = np.stack([win["uw"], win["vw"], win["w"]], -1)[ok]
    det = np.linalg.det(m)
    good = np.abs(det) > 1e-9 * np.maximum(1.0, np.abs(m).max(axis=(1, 2))) ** 3
    coef = np.full((len(m), 3), np.nan)
    if good.any():
        coef[good] = np.linalg.solve(m[good], r[good][..., None])[..., 0]
    slope = np.full((ny, nx), np.nan)
    slope[ok] = np.degrees(np.arctan(np.hypot(coef[:, 0], coef[:, 1])))
    # the cell's own points against the window's plane z = p u + q v + c (u, v from the cell's centre),
    # point by point: the expanded sum of squares loses the residual to cancellation on steep cells
    p, q, c = (np.full(n_cells, np.nan) for _ in range(3))
    p[ok.ravel()], q[ok.ravel()], c[ok.ravel()] = coef[:, 0], coef[:, 1], coef[:, 2]
    residual = w - (p[gf] * u + q[gf] * v + c[gf])
    n = sums["n"]
    sq = np.bincount(gf, weights=residual * residual, minlength=n_cells).reshape(ny, nx)
    with np.errstate(invalid="ignore", divide="ignore"):
        rough = np.where(n > 0, np.sqrt(sq / np.where(n > 0, n, 1)), np.nan)
    return slope, rough


def _steps(height: np.ndarray) -> np.ndarray:
    """The largest height difference to any of the 8 neighbours with a height."""
    ny, nx = height.shape
    p = np.pad(height, 1, constant_values=np.nan)
    step = np.full((ny, nx), np.nan)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di == dj == 0:
                continue
            d = np.abs(p[1 + di:1 + di + ny, 1 + dj:1 + dj + nx] - height)
            step = np.fmax(step, d)
    return step

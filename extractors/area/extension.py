"""Ground extension: a building cell next to ground becomes ground where its normals agree with it.

The paper's phase 4. Ground that the seed and growth missed faces one way,
up, so the cell rule calls its cell building. In a building cell with ground
points in it or in a neighbouring cell, a point whose upward normal differs
by less than E from the mean normal of that ground becomes ground, unless it
lies more than ``extension_height`` above the highest ground point of its
column and the columns around it: the flat top of a car or a slab faces up
too.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .cells import C_BUILDING


@nb.njit(cache=True)
def _sum_by_cell(flat, mask, vec, count, total):
    for i in range(flat.shape[0]):
        if mask[i]:
            c = flat[i]
            count[c] += 1
            total[c, 0] += vec[i, 0]
            total[c, 1] += vec[i, 1]
            total[c, 2] += vec[i, 2]


@nb.njit(cache=True)
def _column_tops(flat, ground, z, nz, top):
    for i in range(flat.shape[0]):
        if ground[i]:
            c = flat[i] // nz
            if z[i] > top[c]:
                top[c] = z[i]


@nb.njit(cache=True, parallel=True)
def _extend(rest, flat, ext_cells, near_unit, up, cos_e, z, ceiling, nz, out):
    """Ground extension: points of the extended cells whose normal agrees with the ground near them,
    no higher than their column's ``ceiling``."""
    for t in nb.prange(rest.shape[0]):
        i = rest[t]
        c = flat[i]
        if ext_cells[c] and z[i] <= ceiling[c // nz] and (up[i, 0] * near_unit[c, 0] + up[i, 1] * near_unit[c, 1]
                                                         + up[i, 2] * near_unit[c, 2]) >= cos_e:
            out[i] = True


def _ceiling(flat, ground, z, shape, height):
    """Per column: the highest ground point in it and the 8 around it, plus ``height`` (inf for None)."""
    ncol = shape[0] * shape[1]
    if height is None:
        return np.full(ncol, np.inf)
    from scipy import ndimage

    top = np.full(ncol, -np.inf)
    _column_tops(flat, ground, z, shape[2], top)
    around = ndimage.maximum_filter(top.reshape(shape[:2]), size=3, mode="constant", cval=-np.inf)
    return around.reshape(-1) + height


def _near_ground(gnorm, offsets):
    """The unit mean ground normal around each cell (the cell and its ``offsets`` neighbours),
    and whether there is ground around it."""
    shape = gnorm.shape[:3]
    near = np.zeros(shape + (3,))
    gp = np.pad(gnorm, [(1, 1)] * 3 + [(0, 0)])
    for o in np.vstack([offsets, [[0, 0, 0]]]):
        near += gp[1 + o[0]:1 + o[0] + shape[0], 1 + o[1]:1 + o[1] + shape[1], 1 + o[2]:1 + o[2] + shape[2]]
    nlen = np.linalg.norm(near, axis=-1)
    has_ground = nlen > 0
    near_unit = np.zeros_like(near)
    near_unit[has_ground] = near[has_ground] / nlen[has_ground, None]
    return near_unit, has_ground


def _extend_ground(cell_grid, flat, ground, up, rest, offsets, p, z):
    """Points of building cells that become ground, and the ground points per cell.

    Parameters
    ----------
    cell_grid : (nx, ny, nz) uint8 array
        Cell classes (``C_*``) before correction.
    flat : (N,) int64 array
        Flat cell index of each point.
    ground : (N,) bool array
        Ground points (seed and growth).
    up : (N, 3) float array
        Unit normals flipped to point up.
    rest : (M,) int64 array
        The points that are not ground.
    offsets : (K, 3) int64 array
        The neighbours of a cell (8 on the 2D grid, 26 on the 3D grid).
    p : AreaParams
        ``extension_deg`` (E), ``extension_height`` and ``ground_extension`` (off: nothing is extended).
    z : (N,) float array
        Each point's height.

    Returns
    -------
    extended : (N,) bool array
        Points that become ground.
    gcount : (nx, ny, nz) int64 array
        Ground points per cell.
    """
    shape = cell_grid.shape
    ncell = cell_grid.size
    gcount = np.zeros(ncell, dtype=np.int64)
    gnorm = np.zeros((ncell, 3))
    _sum_by_cell(flat, ground, up, gcount, gnorm)
    extended = np.zeros(len(flat), dtype=bool)
    if not p.ground_extension:
        return extended, gcount.reshape(shape)
    near_unit, has_ground = _near_ground(gnorm.reshape(shape + (3,)), offsets)
    ext_cells = (cell_grid == C_BUILDING) & has_ground
    if ext_cells.any():
        ceiling = _ceiling(flat, ground, z, shape, p.extension_height)
        _extend(rest, flat, ext_cells.reshape(-1), near_unit.reshape(-1, 3), up,
                math.cos(math.radians(p.extension_deg)), z, ceiling, shape[2], extended)
    return extended, gcount.reshape(shape)

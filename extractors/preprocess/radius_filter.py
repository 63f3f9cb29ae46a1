"""The paper's radius filter: keep the points with enough neighbours within a radius.

The search runs on the level-0 cells of a :class:`~extractors.grid.MortonGrid`
whose cells are at least the radius: a point's neighbours lie in the 27
cells around its own, and the count stops at ``min_neighbours``.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..grid import MortonGrid, neighbour_cells


@nb.njit(cache=True, parallel=True, error_model="numpy", fastmath=True)
def _radius_keep(points, lv, radius, k, keep):
    """``keep[i]``: sorted point ``i`` has ``k`` points (itself included) closer than ``radius``,
    searched in the cells of level ``lv`` (at least ``radius``) around its own."""
    r2 = radius * radius
    ncell = lv.cells.shape[0]
    for c in nb.prange(ncell):
        nb_cells = np.empty(27, dtype=np.int64)
        bricks = np.empty(27, dtype=np.int64)
        # own cell first: most points stop there
        m = neighbour_cells(lv.cells[c], lv.brick_keys, lv.brick_vals, lv.brick_cells, bricks, nb_cells)
        rs = lv.begin[nb_cells[:m]]
        re = lv.end[nb_cells[:m]]
        for i in range(lv.begin[c], lv.end[c]):
            px = points[i, 0]
            py = points[i, 1]
            pz = points[i, 2]
            cnt = 0
            for t in range(m):
                for q in range(rs[t], re[t]):
                    ddx = points[q, 0] - px
                    ddy = points[q, 1] - py
                    ddz = points[q, 2] - pz
                    if ddx * ddx + ddy * ddy + ddz * ddz < r2:
                        cnt += 1
                        if cnt >= k:
                            break
                if cnt >= k:
                    break
            keep[i] = cnt >= k


def radius_filter(xyz: np.ndarray, *, radius: float = 0.3, min_neighbours: int = 5,
                  grid: MortonGrid | None = None) -> np.ndarray:
    """Keep the points that have at least ``min_neighbours`` others within ``radius``.

    Distances are compared strictly (``d < radius``), as Open3D's
    ``remove_radius_outlier(nb_points, radius)`` does, so both keep exactly the
    same points.

    Parameters
    ----------
    xyz : (n, 3) float array
        Point coordinates in metres.
    radius : float, optional
        Search radius in metres.
    min_neighbours : int, optional
        Neighbours needed to keep a point, the point itself not counted.
    grid : MortonGrid, optional
        A grid of ``xyz`` with float64 points and cells of at least ``radius``
        to search; without it (or with smaller cells) one is built.

    Returns
    -------
    keep : (n,) bool array
        True for the points that pass.

    Examples
    --------
    >>> import numpy as np
    >>> pts = np.array([[0, 0, 0], [0.1, 0, 0], [5, 5, 5]], float)
    >>> radius_filter(pts, radius=0.2, min_neighbours=1)
    array([ True,  True, False])
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    if len(xyz) == 0:
        return np.zeros(0, dtype=bool)
    grid = grid if grid is not None and grid.cell_size >= radius else MortonGrid(xyz, radius, depth=0)
    keep = np.zeros(grid.n, dtype=np.bool_)
    # the kernel counts the point itself, hence + 1
    _radius_keep(grid.points, grid.level(0), float(radius), int(min_neighbours) + 1, keep)
    return grid.unsort(keep)


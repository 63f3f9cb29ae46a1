"""Reductions and gathers over (n, 3) arrays on every core, where numpy's run on one, and the
highest point per cell."""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True, parallel=True)
def bounds(xyz):
    """Per-axis minimum and maximum of an (n, 3) array.

    numpy's axis-0 reductions over a C-ordered (n, 3) array stride across rows
    on one core; this takes 64 chunks in parallel.

    Parameters
    ----------
    xyz : (n, 3) float array
        Point coordinates; ``n`` may be 0 (the bounds are then +inf and -inf).

    Returns
    -------
    lo, hi : (3,) float64 arrays
        The smallest and largest coordinate on each axis.

    Examples
    --------
    >>> import numpy as np
    >>> lo, hi = bounds(np.array([[0.0, 5, -1], [2, 3, 4]]))
    >>> lo.tolist(), hi.tolist()
    ([0.0, 3.0, -1.0], [2.0, 5.0, 4.0])
    """
    n = xyz.shape[0]
    nchunk = 64
    lo = np.full((nchunk, 3), np.inf)
    hi = np.full((nchunk, 3), -np.inf)
    step = (n + nchunk - 1) // nchunk
    for c in nb.prange(nchunk):
        for i in range(c * step, min(n, (c + 1) * step)):
            for k in range(3):
                v = xyz[i, k]
                if v < lo[c, k]:
                    lo[c, k] = v
                if v > hi[c, k]:
                    hi[c, k] = v
    out_lo = np.empty(3)
    out_hi = np.empty(3)
    for k in range(3):
        out_lo[k] = lo[:, k].min()
        out_hi[k] = hi[:, k].max()
    return out_lo, out_hi


@nb.njit(cache=True, parallel=True)
def _take_rows(src, idx, sub, out):
    """``out[:] = src[idx] - sub`` for (n, 3) arrays (``out`` may be a transposed view of columns)."""
    for t in nb.prange(idx.shape[0]):
        j = idx[t]
        out[t, 0] = src[j, 0] - sub[0]
        out[t, 1] = src[j, 1] - sub[1]
        out[t, 2] = src[j, 2] - sub[2]


@nb.njit(cache=True)
def gather_rows(src, idx):
    """``src[idx]`` for an (n, 3) array, as float64, in parallel (numpy's fancy indexing is serial).

    Parameters
    ----------
    src : (n, 3) float array
        The rows to pick from.
    idx : (m,) int array
        Row indices, each in 0 .. n - 1.

    Returns
    -------
    rows : (m, 3) float64 array
        ``src[idx]``.

    Examples
    --------
    >>> import numpy as np
    >>> gather_rows(np.arange(9.0).reshape(3, 3), np.array([2, 0]))
    array([[6., 7., 8.],
           [0., 1., 2.]])
    """
    out = np.empty((idx.shape[0], 3), dtype=np.float64)
    _take_rows(src, idx, np.zeros(3), out)
    return out


@nb.njit(cache=True)
def highest_per_cell(cell, z, ncell):
    """The index of the highest point in each cell, in one pass (a sort by height takes n log n).

    Parameters
    ----------
    cell : (n,) int array
        Each point's cell, in 0 .. ncell - 1.
    z : (n,) float array
        Each point's height.
    ncell : int
        The number of cells.

    Returns
    -------
    highest : (ncell,) int64 array
        The first of the highest points of each cell; -1 for a cell with no point.

    Examples
    --------
    >>> import numpy as np
    >>> highest_per_cell(np.array([0, 0, 2, 0]), np.array([1.0, 3.0, 0.5, 3.0]), 3).tolist()
    [1, -1, 2]
    """
    highest = np.full(ncell, -1, dtype=np.int64)
    for i in range(cell.shape[0]):
        c = cell[i]
        h = highest[c]
        if h < 0 or z[i] > z[h]:
            highest[c] = i
    return highest

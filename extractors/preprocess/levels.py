"""The grid level each region's normals search starts at, from its density.

A search block (the 3x3x3 cells around a point's cell) should hold the
point's ``max_neighbours`` nearest neighbours and not many more. On a surface
of density sigma points per square metre the k-th neighbour lies at about
``sqrt(k / (pi sigma))``, so each level-0 cell gets the level whose cells are
:data:`CELL_PER_KTH` times that distance, from the density of its block. The
level-0 cell edge itself is tuned on a sample, so that the most common density
falls right on a level.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..grid import BRICK_BITS, block_cells, bounds, demorton, neighbour_cells

# A grid cell this many times the k-th neighbour distance holds the neighbourhood of most
# points of the cell in the 3x3x3 block around it: on the 5M-point scan and surface sample of
# bench/preprocess.py, 1.0 leaves 26 % and 62 % of the points for a coarser level, 1.25 leaves
# 8 % and 20 %.
CELL_PER_KTH = 1.25


@nb.njit(cache=True, parallel=True, error_model="numpy", fastmath=True)
def _choose_levels(lv0, cell_size, kmax, depth, out):
    """``out[c]``: the level (0 .. ``depth``) whose cells fit the density around cell ``c`` of level 0 (``lv0``)."""
    # a surface of density sigma crossing the 3x3x3 block around a cell leaves ~ 9 sigma size^2
    # points in it (the block, not the cell, so that a surface lying on a cell face counts whole),
    # and the k-th neighbour lies at ~ sqrt(k / (pi sigma))
    cells = lv0.cells
    begin = lv0.begin
    end = lv0.end
    n = cells.shape[0]
    for ch in nb.prange((n + 255) // 256):
        # scratch for 256 cells, and the bricks next to the last cell's own (see block_cells)
        block = np.empty(27, dtype=np.int64)
        bricks = np.empty(27, dtype=np.int64)
        own = np.int64(-1)
        for c in range(ch * 256, min(n, (ch + 1) * 256)):
            cx, cy, cz = demorton(cells[c])
            if (cells[c] >> BRICK_BITS) != own:     # consecutive cells mostly share their bricks
                own = cells[c] >> BRICK_BITS
                bricks[:] = -2
            block_cells(cx, cy, cz, lv0.brick_keys, lv0.brick_vals, lv0.brick_cells, bricks, block)
            total = 0
            for b in range(27):
                if block[b] >= 0:
                    total += end[block[b]] - begin[block[b]]
            sigma = total / (9.0 * cell_size * cell_size)
            dk = math.sqrt(kmax / (math.pi * sigma))
            lv = int(math.floor(math.log2(cell_size / (CELL_PER_KTH * dk)) + 0.5))
            out[c] = min(max(lv, 0), depth)


@nb.njit(cache=True, parallel=True)
def _searched_cells(begin, end, level_of_cell, level, resolved):
    """The level-0 cells holding a point that the search at ``level`` takes: one that starts at
    this level, or an unresolved one that started finer."""
    n = begin.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    for c in nb.prange(n):
        if level_of_cell[c] == level:
            out[c] = True
        elif level_of_cell[c] > level:
            for i in range(begin[c], end[c]):
                if not resolved[i]:
                    out[c] = True
                    break
    return out


@nb.njit(cache=True, parallel=True)
def _with_neighbours(lv, flags):
    """The flagged cells of level ``lv`` and their 26 neighbours."""
    n = lv.cells.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    for ch in nb.prange((n + 255) // 256):
        nb_cells = np.empty(27, dtype=np.int64)
        bricks = np.empty(27, dtype=np.int64)
        for c in range(ch * 256, min(n, (ch + 1) * 256)):
            if flags[c]:
                m = neighbour_cells(lv.cells[c], lv.brick_keys, lv.brick_vals, lv.brick_cells, bricks, nb_cells)
                for b in range(m):
                    out[nb_cells[b]] = True     # threads may write the same True: no order matters
    return out


@nb.njit(cache=True, parallel=True)
def _cells_to_search(begin, end, point_level, level, resolved):
    """Indices of this level's cells that hold a point not yet resolved whose level-0 cell searches
    at this level or finer (its first visit when it is this level: none resolved yet)."""
    n = begin.shape[0]
    flag = np.zeros(n, dtype=np.bool_)
    for c in nb.prange(n):
        first = point_level[begin[c]]
        if first == level:
            flag[c] = True
        elif first > level:
            for i in range(begin[c], end[c]):
                if not resolved[i]:
                    flag[c] = True
                    break
    return np.flatnonzero(flag)


@nb.njit(cache=True, parallel=True)
def _cell_keys(xyz, cell, lo, hi):
    """The cell (edge ``cell``, from corner ``lo``; ``hi`` bounds the points) of every point, as
    one integer per point."""
    ny = np.int64((hi[1] - lo[1]) / cell) + 1
    nz = np.int64((hi[2] - lo[2]) / cell) + 1
    keys = np.empty(xyz.shape[0], dtype=np.int64)
    for i in nb.prange(xyz.shape[0]):
        keys[i] = ((np.int64((xyz[i, 0] - lo[0]) / cell) * ny + np.int64((xyz[i, 1] - lo[1]) / cell)) * nz
                   + np.int64((xyz[i, 2] - lo[2]) / cell))
    return keys


@nb.njit(cache=True)
def _median_run_length(keys):
    """Median over the sorted ``keys`` of the length of the run each one is in."""
    m = keys.shape[0]
    runs = np.empty(m, dtype=np.int64)
    nrun = 0
    start = 0
    for t in range(1, m + 1):
        if t == m or keys[t] != keys[t - 1]:
            runs[nrun] = t - start
            nrun += 1
            start = t
    lengths = np.sort(runs[:nrun])
    # each point of a cell of n points counts n: the two middle values of those m counts
    lo_rank = (m - 1) // 2
    hi_rank = m // 2
    seen = 0
    a = -1
    b = -1
    for r in range(nrun):
        seen += lengths[r]
        if a < 0 and seen > lo_rank:
            a = lengths[r]
        if seen > hi_rank:
            b = lengths[r]
            break
    return 0.5 * (a + b)


def _median_cell_count(xyz: np.ndarray, step: int, cell: float) -> float:
    """Median over every ``step``-th point of the number of those points in its cell (edge ``cell``)."""
    sample = xyz[::step]
    keys = _cell_keys(sample, cell, *bounds(sample))     # cells from the sample's own corner
    keys.sort()     # numpy's SIMD sort, several times numba's
    return float(_median_run_length(keys))


def _tuned_cell_size(xyz: np.ndarray, radius: float, kmax: int, sample: int = 16) -> float:
    """Level-0 cell edge (>= radius) such that a grid level fits the typical density exactly.

    Levels halve the cell edge, so a fixed edge can miss the best size by up to
    a factor of 1.4; tuning the base edge on a sample (every ``sample``-th
    point) puts the most common density right on a level.
    """
    if (len(xyz) + sample - 1) // sample < 64:
        return radius
    sigma = _median_cell_count(xyz, sample, radius) * sample / (radius * radius)
    ideal = CELL_PER_KTH * math.sqrt(kmax / (math.pi * sigma))
    if ideal >= radius:
        return float(ideal)
    level = math.ceil(math.log2(radius / ideal))
    return float(ideal * 2 ** level)


@nb.njit(cache=True, parallel=True)
def _point_levels(begin0, end0, level_of_cell0, out):
    """Each sorted point's starting level: its level-0 cell's."""
    for c in nb.prange(level_of_cell0.shape[0]):
        for i in range(begin0[c], end0[c]):
            out[i] = level_of_cell0[c]


"""A regular grid over a point cloud, in Morton order, for fast neighbour search.

The paper cuts the nearest-neighbour search with a regular grid. Here the grid
is hierarchical for free: points are sorted once by the Morton (Z-order) key of
their finest cell, so the cells of every coarser level (edge ``cell_size * 2**k``)
are contiguous runs of the same sorted array. A search can then pick, per
region, the level whose cells hold about as many points as it needs: dense
scan patches near a terrestrial scanner and sparse far ones both cost a few
dozen distance computations per point.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .arrays import bounds
from .bricks import _build_bricks
from .morton import MAX_BITS
from .runs import _runs_within, sorted_runs
from .sort import _sorted_points


class Level(NamedTuple):
    """The cells of one grid level: Morton keys, their point ranges [begin, end) in the sorted
    points, and the tables that find a cell from its key (see :func:`~extractors.grid.bricks.block_cells`).

    A named tuple, so that numba kernels take a level as one argument.
    """

    size: float                 # cell edge
    shift: int                  # low bits of the finest keys that the level's keys leave out
    cells: np.ndarray           # (m,) int64 Morton keys of the occupied cells, ascending
    begin: np.ndarray           # (m,) int64 first sorted point of each cell
    end: np.ndarray             # (m,) int64 one past its last
    brick_keys: np.ndarray      # hash table of the occupied bricks: keys,
    brick_vals: np.ndarray      # and their indices
    brick_cells: np.ndarray     # (bricks * 64,) int32 each brick's cell indices, -1 where empty


class MortonGrid:
    """Points sorted by Morton key of cells of edge ``fine = cell_size / 2**depth``.

    Parameters
    ----------
    xyz : (n, 3) float array
        Point coordinates (metres, local frame).
    cell_size : float
        Edge of the coarsest cells (level 0), usually the search radius.
    depth : int, optional
        Number of halvings below level 0; reduced automatically so that keys
        fit 21 bits per axis.
    local : bool, optional
        Keep the sorted points as float32 offsets from ``origin``, in columns
        (``local``, shape (3, n): half the memory, about 10 um of rounding over a
        150 m scene) instead of float64 coordinates (``points``). Searches that
        only need neighbour offsets read half the bytes, a vector at a time.
    warm : sequence of arrays, optional
        Fresh arrays of the caller's to map while numpy sorts on one core
        (clouds of ``PAGE_IN_POINTS`` and more): their first writes then do not
        fault.

    Attributes
    ----------
    n : int
        Number of points.
    origin : (3,) float64 array
        Corner of cell (0, 0, 0), a multiple of ``cell_size`` one cell below the points.
    fine : float
        Edge of the finest cells, whose keys the points are sorted by.
    order : (n,) int array
        The input index of each sorted point.
    keys : (n,) int64 array
        The sorted points' Morton keys of their finest cells.
    points : (n, 3) float64 array or None
        The sorted points (None when ``local``).
    local : (3, n) float32 array or None
        The sorted points less ``origin``, in columns (None unless ``local``).

    Examples
    --------
    >>> import numpy as np
    >>> xyz = np.array([[0.9, 0.1, 0.1], [0.1, 0.1, 0.1], [0.1, 0.1, 0.9]])
    >>> grid = MortonGrid(xyz, 1.0, depth=1)
    >>> grid.order.tolist(), grid.fine
    ([1, 0, 2], 0.5)
    >>> lv = grid.level(0)
    >>> lv.cells.tolist(), lv.begin.tolist(), lv.end.tolist()
    ([7], [0], [3])
    >>> grid.unsort(grid.keys).tolist()
    [57, 56, 60]
    """

    def __init__(self, xyz: np.ndarray, cell_size: float, depth: int = 5, local: bool = False, warm=()):
        xyz = np.ascontiguousarray(xyz, dtype=np.float64)
        if xyz.ndim != 2 or xyz.shape[1] != 3:
            raise ValueError(f"points must be an (n, 3) array, got shape {xyz.shape}")
        if not cell_size > 0:
            raise ValueError(f"cell size must be positive, got {cell_size}")
        self.n = xyz.shape[0]
        lo, hi = bounds(xyz) if self.n else (np.zeros(3), np.zeros(3))
        # level-0 cells are aligned on a multiple of cell_size so grids of the same size agree
        self.origin = np.floor(lo / cell_size) * cell_size - cell_size
        extent = float((hi - self.origin).max()) + cell_size
        while depth > 0 and extent / (cell_size / 2 ** depth) >= 2 ** MAX_BITS:
            depth -= 1
        if extent / cell_size >= 2 ** MAX_BITS:
            raise ValueError(f"cloud extent {extent:.1f} m is too large for cells of {cell_size} m")
        self.cell_size = float(cell_size)
        self.depth = depth
        self.fine = self.cell_size / 2 ** depth
        key_bits = 3 * max(int(v).bit_length() for v in (hi - self.origin) / self.fine + 1)
        self.order, self.keys, sorted_xyz = _sorted_points(xyz, self.origin, self.fine, key_bits, local, warm)
        self.points = None if local else sorted_xyz
        self.local = sorted_xyz if local else None
        self._levels: dict[int, Level] = {}

    def level(self, level: int) -> Level:
        """Cells of edge ``cell_size / 2**level`` (level 0 is the coarsest)."""
        if not 0 <= level <= self.depth:
            raise ValueError(f"level {level} outside 0..{self.depth}")
        if level not in self._levels:
            shift = 3 * (self.depth - level)
            cells, starts = sorted_runs(self.keys, shift)
            self._levels[level] = Level(self.cell_size / 2 ** level, shift, cells, starts[:-1], starts[1:],
                                        *_build_bricks(cells))
        return self._levels[level]

    def level_within(self, level: int, chosen0: np.ndarray) -> Level:
        """The cells of ``level`` that lie in the chosen level-0 cells only (not cached).

        A search confined to some regions needs the fine cells of those regions,
        not a table of every fine cell of the cloud.
        """
        lv0 = self.level(0)
        shift = 3 * (self.depth - level)
        cells, begin, end = _runs_within(self.keys, shift, np.append(lv0.begin, self.n), np.asarray(chosen0, np.int64))
        return Level(self.cell_size / 2 ** level, shift, cells, begin, end, *_build_bricks(cells))

    def unsort(self, values: np.ndarray) -> np.ndarray:
        """Values computed in sorted order, put back in the input order."""
        out = np.empty_like(values)
        out[self.order] = values
        return out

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

from dataclasses import dataclass

import numba as nb
import numpy as np

MAX_BITS = 21  # per axis: 63-bit Morton keys


@nb.njit(cache=True, inline="always")
def _spread(v):
    v = v & 0x1FFFFF
    v = (v | (v << 32)) & 0x1F00000000FFFF
    v = (v | (v << 16)) & 0x1F0000FF0000FF
    v = (v | (v << 8)) & 0x100F00F00F00F00F
    v = (v | (v << 4)) & 0x10C30C30C30C30C3
    v = (v | (v << 2)) & 0x1249249249249249
    return v


@nb.njit(cache=True, inline="always")
def _compact(v):
    v = v & 0x1249249249249249
    v = (v ^ (v >> 2)) & 0x10C30C30C30C30C3
    v = (v ^ (v >> 4)) & 0x100F00F00F00F00F
    v = (v ^ (v >> 8)) & 0x1F0000FF0000FF
    v = (v ^ (v >> 16)) & 0x1F00000000FFFF
    v = (v ^ (v >> 32)) & 0x1FFFFF
    return v


@nb.njit(cache=True, inline="always")
def morton(ix, iy, iz):
    return _spread(np.int64(ix)) | (_spread(np.int64(iy)) << 1) | (_spread(np.int64(iz)) << 2)


@nb.njit(cache=True, inline="always")
def demorton(key):
    return _compact(key), _compact(key >> 1), _compact(key >> 2)


@nb.njit(cache=True, parallel=True)
def _keys(xyz, origin, fine, out):
    inv = 1.0 / fine
    for i in nb.prange(xyz.shape[0]):
        ix = np.int64((xyz[i, 0] - origin[0]) * inv)
        iy = np.int64((xyz[i, 1] - origin[1]) * inv)
        iz = np.int64((xyz[i, 2] - origin[2]) * inv)
        out[i] = morton(ix, iy, iz)


@nb.njit(cache=True, parallel=True)
def bounds(xyz):
    """Per-axis minimum and maximum of an (n, 3) array (numpy's axis-0 reductions are slow here)."""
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
def gather_rows(src, idx):
    """``src[idx]`` for an (n, 3) array, as float64, in parallel (numpy's fancy indexing is serial)."""
    out = np.empty((idx.shape[0], 3), dtype=np.float64)
    for t in nb.prange(idx.shape[0]):
        j = idx[t]
        out[t, 0] = src[j, 0]
        out[t, 1] = src[j, 1]
        out[t, 2] = src[j, 2]
    return out


@nb.njit(cache=True)
def sorted_runs(keys, shift):
    """Start of each run of equal ``keys >> shift`` in a sorted key array (plus the end)."""
    n = keys.shape[0]
    count = 1 if n else 0
    for i in range(1, n):
        if (keys[i] >> shift) != (keys[i - 1] >> shift):
            count += 1
    starts = np.empty(count + 1, dtype=np.int64)
    cells = np.empty(count, dtype=np.int64)
    if n == 0:
        starts[0] = 0
        return cells, starts
    c = 0
    starts[0] = 0
    cells[0] = keys[0] >> shift
    for i in range(1, n):
        k = keys[i] >> shift
        if k != (keys[i - 1] >> shift):
            c += 1
            starts[c] = i
            cells[c] = k
    starts[count] = n
    return cells, starts


@nb.njit(cache=True, inline="always")
def _slot(key, mask):
    h = np.uint64(key) * np.uint64(0x9E3779B97F4A7C15)
    return np.int64((h >> np.uint64(20)) & np.uint64(mask))


@nb.njit(cache=True)
def _build_hash(cells):
    size = 1
    while size < 2 * cells.shape[0] + 1:
        size *= 2
    table_keys = np.full(size, -1, dtype=np.int64)
    table_vals = np.empty(size, dtype=np.int64)
    mask = size - 1
    for c in range(cells.shape[0]):
        s = _slot(cells[c], mask)
        while table_keys[s] != -1:
            s = (s + 1) & mask
        table_keys[s] = cells[c]
        table_vals[s] = c
    return table_keys, table_vals


@nb.njit(cache=True, inline="always")
def lookup(table_keys, table_vals, key):
    """Index of the cell with Morton ``key`` at this level, or -1."""
    mask = table_keys.shape[0] - 1
    s = _slot(key, mask)
    while True:
        k = table_keys[s]
        if k == key:
            return table_vals[s]
        if k == -1:
            return -1
        s = (s + 1) & mask


@nb.njit(cache=True, parallel=True)
def _runs_within(keys, shift, starts0, chosen):
    """Runs of equal ``keys >> shift`` inside the chosen level-0 cells (begin, end per run)."""
    m = chosen.shape[0]
    per = np.zeros(m + 1, dtype=np.int64)
    for t in nb.prange(m):
        c = chosen[t]
        a = starts0[c]
        b = starts0[c + 1]
        n = 1 if b > a else 0
        for i in range(a + 1, b):
            n += (keys[i] >> shift) != (keys[i - 1] >> shift)
        per[t + 1] = n
    off = np.cumsum(per)
    total = off[m]
    cells = np.empty(total, dtype=np.int64)
    begin = np.empty(total, dtype=np.int64)
    end = np.empty(total, dtype=np.int64)
    for t in nb.prange(m):
        c = chosen[t]
        a = starts0[c]
        b = starts0[c + 1]
        r = off[t]
        if b > a:
            cells[r] = keys[a] >> shift
            begin[r] = a
        for i in range(a + 1, b):
            if (keys[i] >> shift) != (keys[i - 1] >> shift):
                end[r] = i
                r += 1
                cells[r] = keys[i] >> shift
                begin[r] = i
        if b > a:
            end[r] = b
    return cells, begin, end


@nb.njit(cache=True, inline="always")
def neighbour_cells(key, table_keys, table_vals, out):
    """Indices of the occupied cells of the 3x3x3 block around cell ``key`` (itself first); returns how many."""
    cx, cy, cz = demorton(key)
    own = lookup(table_keys, table_vals, key)
    m = 0
    if own >= 0:
        out[0] = own
        m = 1
    for dx in range(-1, 2):
        for dy in range(-1, 2):
            for dz in range(-1, 2):
                if dx == 0 and dy == 0 and dz == 0:
                    continue
                j = lookup(table_keys, table_vals, morton(cx + dx, cy + dy, cz + dz))
                if j >= 0:
                    out[m] = j
                    m += 1
    return m


@nb.njit(cache=True, parallel=True)
def _pack(keys, bits, out):
    for i in nb.prange(keys.shape[0]):
        out[i] = (keys[i] << bits) | i


@nb.njit(cache=True, parallel=True)
def _unpack(packed, bits, order, keys):
    mask = (np.int64(1) << bits) - 1
    for t in nb.prange(packed.shape[0]):
        order[t] = packed[t] & mask
        keys[t] = packed[t] >> bits


def sort_keys(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``order = argsort(keys)`` and ``keys[order]``, faster than numpy's argsort when they fit.

    numpy sorts int64 values with SIMD several times faster than it argsorts
    them (5M keys: 0.05 s against 0.16 s in a one-off timing), so when a key and the point index
    fit in 63 bits together the index goes into the low bits of the values
    sorted. Coarse grids (the radius filter's) fit; otherwise ``np.argsort``.
    """
    n = keys.shape[0]
    bits = max(1, int(n - 1).bit_length())
    if n < 2 or int(keys.max()).bit_length() + bits > 63:
        order = np.argsort(keys)
        return order, keys[order]
    packed = np.empty(n, dtype=np.int64)
    _pack(keys, bits, packed)
    packed.sort()
    order = np.empty(n, dtype=np.int64)
    out = np.empty(n, dtype=np.int64)
    _unpack(packed, bits, order, out)
    return order, out


@dataclass
class Level:
    """The cells of one grid level: Morton keys, their point ranges [begin, end) in the sorted
    points, and a hash from key to cell index."""

    size: float
    shift: int
    cells: np.ndarray
    begin: np.ndarray
    end: np.ndarray
    table_keys: np.ndarray
    table_vals: np.ndarray


class MortonGrid:
    """Points sorted by Morton key of cells of edge ``fine = cell_size / 2**depth``.

    Parameters
    ----------
    xyz : (n, 3) float64
        Point coordinates (metres, local frame).
    cell_size : float
        Edge of the coarsest cells (level 0), usually the search radius.
    depth : int
        Number of halvings below level 0; reduced automatically so that keys
        fit 21 bits per axis.
    """

    def __init__(self, xyz: np.ndarray, cell_size: float, depth: int = 5):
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
        keys = np.empty(self.n, dtype=np.int64)
        _keys(xyz, self.origin, self.fine, keys)
        self.order, self.keys = sort_keys(keys)
        self.points = gather_rows(xyz, self.order)
        self._levels: dict[int, Level] = {}

    def level(self, level: int) -> Level:
        """Cells of edge ``cell_size / 2**level`` (level 0 is the coarsest)."""
        if not 0 <= level <= self.depth:
            raise ValueError(f"level {level} outside 0..{self.depth}")
        if level not in self._levels:
            shift = 3 * (self.depth - level)
            cells, starts = sorted_runs(self.keys, shift)
            tk, tv = _build_hash(cells)
            self._levels[level] = Level(self.cell_size / 2 ** level, shift, cells, starts[:-1], starts[1:], tk, tv)
        return self._levels[level]

    def level_within(self, level: int, chosen0: np.ndarray) -> Level:
        """The cells of ``level`` that lie in the chosen level-0 cells only (not cached).

        A search confined to some regions needs the fine cells of those regions,
        not a table of every fine cell of the cloud.
        """
        lv0 = self.level(0)
        shift = 3 * (self.depth - level)
        cells, begin, end = _runs_within(self.keys, shift, np.append(lv0.begin, self.n), np.asarray(chosen0, np.int64))
        tk, tv = _build_hash(cells)
        return Level(self.cell_size / 2 ** level, shift, cells, begin, end, tk, tv)

    def unsort(self, values: np.ndarray) -> np.ndarray:
        """Values computed in sorted order, put back in the input order."""
        out = np.empty_like(values)
        out[self.order] = values
        return out

"""Finding a grid cell, and the 26 around it, from its Morton key: bricks of 4 x 4 x 4 cells.

A hash table holds the occupied bricks (a cell's Morton key without its low
``BRICK_BITS``), and every brick a dense table of its 64 cells. The 26
neighbours of a cell mostly share its brick, so a search reads a few cache
lines instead of probing a hash table of every cell once per neighbour.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .morton import demorton, morton

BRICK_BITS = 6


@nb.njit(cache=True, inline="always")
def _slot(key, mask):
    """Fibonacci hashing: the high bits of the key times 2**64 / golden ratio."""
    h = np.uint64(key) * np.uint64(0x9E3779B97F4A7C15)
    return np.int64((h >> np.uint64(20)) & np.uint64(mask))


@nb.njit(cache=True)
def _build_hash(cells):
    """An open-addressing table (keys, values) mapping each of ``cells`` to its index; at most half full."""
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
def _hash_get(table_keys, table_vals, key):
    """The value of ``key`` in a table of :func:`_build_hash`, -1 if absent."""
    mask = table_keys.shape[0] - 1
    s = _slot(key, mask)
    while True:
        k = table_keys[s]
        if k == key:
            return table_vals[s]
        if k == -1:
            return -1
        s = (s + 1) & mask


@nb.njit(cache=True)
def _build_bricks(cells):
    """Hash of the occupied bricks of sorted ``cells`` and each brick's 64 cell indices (-1: empty)."""
    nbrick = 0
    for c in range(cells.shape[0]):
        if c == 0 or (cells[c] >> BRICK_BITS) != (cells[c - 1] >> BRICK_BITS):
            nbrick += 1
    bricks = np.empty(nbrick, dtype=np.int64)
    brick_cells = np.full(nbrick * 64, -1, dtype=np.int32)
    b = -1
    for c in range(cells.shape[0]):
        if c == 0 or (cells[c] >> BRICK_BITS) != (cells[c - 1] >> BRICK_BITS):
            b += 1
            bricks[b] = cells[c] >> BRICK_BITS
        brick_cells[b * 64 + (cells[c] & 63)] = c
    brick_keys, brick_vals = _build_hash(bricks)
    return brick_keys, brick_vals, brick_cells


@nb.njit(cache=True, inline="always")
def brick_child(x, y, z):
    """Position of cell (x, y, z) in its brick's table: the low 2 bits of each axis, interleaved.

    Parameters
    ----------
    x, y, z : int
        Cell indices.

    Returns
    -------
    child : int
        0 .. 63, the low ``BRICK_BITS`` of the cell's Morton key.

    Examples
    --------
    >>> brick_child(5, 2, 3) == morton(5, 2, 3) & 63
    True
    """
    return (x & 1) | ((y & 1) << 1) | ((z & 1) << 2) | ((x & 2) << 2) | ((y & 2) << 3) | ((z & 2) << 4)


@nb.njit(cache=True, inline="always")
def brick_of(bricks, bx, by, bz, obx, oby, obz, brick_keys, brick_vals):
    """Index of brick (bx, by, bz) next to brick (obx, oby, obz), looked up once and kept in ``bricks``.

    Parameters
    ----------
    bricks : (27,) int64 array
        The bricks around (obx, oby, obz) looked up so far, -2 where not yet.
    bx, by, bz : int
        The brick wanted, at most one brick away from (obx, oby, obz) on each axis.
    obx, oby, obz : int
        The brick whose neighbours ``bricks`` caches.
    brick_keys, brick_vals : int64 arrays
        The hash table of the occupied bricks (a grid level's).

    Returns
    -------
    index : int
        The brick's index, -1 if it holds no cell.

    Examples
    --------
    >>> import numpy as np
    >>> keys, vals, _ = _build_bricks(np.array([morton(4, 0, 0)]))
    >>> bricks = np.full(27, -2)
    >>> brick_of(bricks, 1, 0, 0, 0, 0, 0, keys, vals), brick_of(bricks, 0, 0, 0, 0, 0, 0, keys, vals)
    (0, -1)
    """
    t = (bx - obx + 1) * 9 + (by - oby + 1) * 3 + (bz - obz + 1)
    b = bricks[t]
    if b == -2:
        b = _hash_get(brick_keys, brick_vals, morton(bx, by, bz))
        bricks[t] = b
    return b


@nb.njit(cache=True, inline="always")
def block_cells(cx, cy, cz, brick_keys, brick_vals, brick_cells, bricks, out):
    """Indices of the 27 cells of the 3x3x3 block around cell (cx, cy, cz), -1 where empty.

    Parameters
    ----------
    cx, cy, cz : int
        The middle cell's indices (each at least 1).
    brick_keys, brick_vals, brick_cells : arrays
        A grid level's tables (:class:`~extractors.grid.morton_grid.Level`).
    bricks : (27,) int64 array
        Caches the bricks next to the cell's own, -2 until looked up: the
        caller resets it when the own brick changes, so that consecutive
        cells share the lookups.
    out : (27,) int64 array
        Receives the cell indices in (dx, dy, dz) order; the cell itself is ``out[13]``.

    Examples
    --------
    >>> import numpy as np
    >>> cells = np.sort([morton(1, 1, 1), morton(2, 1, 1), morton(1, 1, 2)])
    >>> keys, vals, table = _build_bricks(cells)
    >>> out = np.empty(27, np.int64)
    >>> block_cells(1, 1, 1, keys, vals, table, np.full(27, -2), out)
    >>> [(t, int(out[t])) for t in range(27) if out[t] >= 0]
    [(13, 0), (14, 2), (22, 1)]
    """
    obx = cx >> 2
    oby = cy >> 2
    obz = cz >> 2
    t = 0
    for dx in range(-1, 2):
        for dy in range(-1, 2):
            for dz in range(-1, 2):
                x = cx + dx
                y = cy + dy
                z = cz + dz
                b = brick_of(bricks, x >> 2, y >> 2, z >> 2, obx, oby, obz, brick_keys, brick_vals)
                out[t] = -1 if b < 0 else brick_cells[b * 64 + brick_child(x, y, z)]
                t += 1


@nb.njit(cache=True, inline="always")
def neighbour_cells(key, brick_keys, brick_vals, brick_cells, bricks, out):
    """Indices of the occupied cells of the 3x3x3 block around cell ``key``, itself first.

    Parameters
    ----------
    key : int
        The middle cell's Morton key (its indices each at least 1).
    brick_keys, brick_vals, brick_cells : arrays
        A grid level's tables (:class:`~extractors.grid.morton_grid.Level`).
    bricks, out : (27,) int64 arrays
        Scratch space; ``out`` receives the cell indices.

    Returns
    -------
    m : int
        How many of ``out`` hold a cell: ``out[0]`` is the cell itself when occupied.

    Examples
    --------
    >>> import numpy as np
    >>> cells = np.sort([morton(1, 1, 1), morton(2, 1, 1), morton(9, 9, 9)])
    >>> keys, vals, table = _build_bricks(cells)
    >>> out = np.empty(27, np.int64)
    >>> m = neighbour_cells(morton(2, 1, 1), keys, vals, table, np.empty(27, np.int64), out)
    >>> out[:m].tolist()
    [1, 0]
    """
    cx, cy, cz = demorton(key)
    for t in range(27):
        bricks[t] = -2
    block_cells(cx, cy, cz, brick_keys, brick_vals, brick_cells, bricks, out)
    own = out[13]
    m = 0
    for t in range(27):
        if out[t] >= 0 and t != 13:
            out[m] = out[t]     # m <= t: nothing unread is overwritten
            m += 1
    if own >= 0:
        for u in range(m, 0, -1):
            out[u] = out[u - 1]
        out[0] = own
        m += 1
    return m

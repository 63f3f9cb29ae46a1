"""Sorting keys, and points by the Morton key of their cells, with numpy's value sort.

numpy sorts int64 values with SIMD several times faster than it argsorts
them. So the sorts here pack each point's index into the low bits of the
values sorted, under as many of the key's high bits as fit, and unpack the
order afterwards; the few runs of points whose high bits tie are then put in
full key order.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numba as nb
import numpy as np

from .arrays import _take_rows, gather_rows
from .memory import empty, map_now
from .morton import _SPREAD3, pack_cells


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
    """A stable argsort of ``keys`` and the sorted keys, faster than ``np.argsort`` when they fit.

    When a key and the point index fit in 63 bits together, the index goes
    into the low bits of the values sorted (numpy's value sort is several
    times faster than its argsort); otherwise a stable ``np.argsort``. Ties
    keep the input order either way.

    Parameters
    ----------
    keys : (n,) int64 array
        Non-negative keys.

    Returns
    -------
    order : (n,) int64 array
        The stable argsort of ``keys``.
    sorted_keys : (n,) int64 array
        ``keys[order]``.

    Examples
    --------
    >>> import numpy as np
    >>> order, sorted_keys = sort_keys(np.array([5, 1, 5, 0]))
    >>> order.tolist(), sorted_keys.tolist()
    ([3, 1, 0, 2], [0, 1, 5, 5])
    """
    n = keys.shape[0]
    bits = max(1, int(n - 1).bit_length())
    if n < 2 or int(keys.max()).bit_length() + bits > 63:
        order = np.argsort(keys, kind="stable")
        return order, keys[order]
    packed = np.empty(n, dtype=np.int64)
    _pack(keys, bits, packed)
    packed.sort()
    order = np.empty(n, dtype=np.int64)
    out = np.empty(n, dtype=np.int64)
    _unpack(packed, bits, order, out)
    return order, out


@nb.njit(cache=True, inline="always")
def _sorted_key(xyz, j, origin, inv, high, shift):
    """A point's full key from the high bits it was sorted by and its own low bits: these
    interleave the low 3 bits of each axis (shift <= MAX_RUN_BITS)."""
    ix = np.int64((xyz[j, 0] - origin[0]) * inv) & 7
    iy = np.int64((xyz[j, 1] - origin[1]) * inv) & 7
    iz = np.int64((xyz[j, 2] - origin[2]) * inv) & 7
    low = _SPREAD3[ix] | (_SPREAD3[iy] << 1) | (_SPREAD3[iz] << 2)
    return (high << shift) | (low & ((np.int64(1) << shift) - 1))


@nb.njit(cache=True, parallel=True)
def _gather(xyz, origin, fine, packed, shift, bits, order, rows, sub):
    """Split the sorted ``packed`` values (indices in their low ``bits`` under the keys' high
    bits, as packed by :func:`~extractors.grid.morton.pack_cells`): the indices go to ``order``,
    the full sorted keys replace the values, and the sorted points less ``sub`` go to ``rows``
    ((n, 3): float64 rows, or the transposed view of float32 columns)."""
    inv = 1.0 / fine
    mask = (np.int64(1) << bits) - 1
    for t in nb.prange(packed.shape[0]):
        j = packed[t] & mask
        packed[t] = _sorted_key(xyz, j, origin, inv, packed[t] >> bits, shift)
        order[t] = j
        rows[t, 0] = xyz[j, 0] - sub[0]
        rows[t, 1] = xyz[j, 1] - sub[1]
        rows[t, 2] = xyz[j, 2] - sub[2]


@nb.njit(cache=True)
def _sort_run(r0, r1, shift, order, keys, points):
    """Put one long run in order of its low ``shift`` key bits (the high ones are shared), ties
    in place: a counting sort (stable, one pass to count and one to move)."""
    m = r1 - r0
    low = (np.int64(1) << shift) - 1
    slot = np.zeros(low + 2, dtype=np.int64)
    for u in range(r0, r1):
        slot[(keys[u] & low) + 1] += 1
    for v in range(1, low + 2):
        slot[v] += slot[v - 1]
    tk = np.empty(m, dtype=np.int64)
    to = np.empty(m, dtype=order.dtype)
    tp = np.empty((m, 3), dtype=points.dtype)
    for u in range(r0, r1):
        v = slot[keys[u] & low]
        slot[keys[u] & low] = v + 1
        tk[v] = keys[u]
        to[v] = order[u]
        tp[v, 0] = points[u, 0]
        tp[v, 1] = points[u, 1]
        tp[v, 2] = points[u, 2]
    for u in range(m):
        keys[r0 + u] = tk[u]
        order[r0 + u] = to[u]
        points[r0 + u, 0] = tp[u, 0]
        points[r0 + u, 1] = tp[u, 1]
        points[r0 + u, 2] = tp[u, 2]


@nb.njit(cache=True, inline="always")
def _insertion_sort_run(r0, r1, order, keys, points):
    """Put one short run in key order by insertion, ties in place."""
    for t in range(r0 + 1, r1):
        k = keys[t]
        if k >= keys[t - 1]:
            continue
        o = order[t]
        x = points[t, 0]
        y = points[t, 1]
        z = points[t, 2]
        u = t - 1
        while u >= r0 and keys[u] > k:
            keys[u + 1] = keys[u]
            order[u + 1] = order[u]
            points[u + 1, 0] = points[u, 0]
            points[u + 1, 1] = points[u, 1]
            points[u + 1, 2] = points[u, 2]
            u -= 1
        keys[u + 1] = k
        order[u + 1] = o
        points[u + 1, 0] = x
        points[u + 1, 1] = y
        points[u + 1, 2] = z


@nb.njit(cache=True, parallel=True)
def _order_runs(shift, order, keys, points):
    """Put each run of equal ``keys >> shift`` (sorted by those high bits only, ties in input
    order) in full key order, ties in input order, in place: the usual runs of a few points by
    insertion, longer ones by a counting sort of their low key bits. ``points`` is (n, 3):
    rows, or the transposed view of columns."""
    sort_from = max(8, (1 << shift) >> 2)     # the counting sort passes over 2**shift counters
    n = keys.shape[0]
    nchunk = 256
    step = (n + nchunk - 1) // nchunk
    for ch in nb.prange(nchunk):
        # a chunk owns the runs that start inside it
        r0 = min(n, ch * step)
        b = min(n, (ch + 1) * step)
        while 0 < r0 < n and (keys[r0] >> shift) == (keys[r0 - 1] >> shift):
            r0 += 1
        while b < n and (keys[b] >> shift) == (keys[b - 1] >> shift):
            b += 1
        while r0 < b:
            high = keys[r0] >> shift
            r1 = r0 + 1
            while r1 < b and (keys[r1] >> shift) == high:
                r1 += 1
            if r1 - r0 > sort_from:
                _sort_run(r0, r1, shift, order, keys, points)
            else:
                _insertion_sort_run(r0, r1, order, keys, points)
            r0 = r1


# Clouds from this size on page in the gather's arrays during the sort.
PAGE_IN_POINTS = 1 << 20

# Key bits left out of the value sort at most (each run of up to 2**9 cells is ordered after
# it); more, and the grid takes a stable argsort of the keys.
MAX_RUN_BITS = 9


def _sorted_points(xyz: np.ndarray, origin: np.ndarray, fine: float, key_bits: int, local: bool = False,
                   warm=()):
    """The points in Morton order of their cells of edge ``fine``: ``order`` (a stable argsort
    of the keys; int32 below 2**31 points), the sorted keys and points (float32 offsets from
    ``origin`` when ``local``).

    The point index goes into the values' low bits and as many of the keys'
    high bits as fit above it; the runs of equal high bits (a few points) are
    then put in full key order. Local points come as columns (3, n). No array
    of unsorted keys is kept: fresh memory costs page faults. The gather's
    arrays, and the caller's ``warm`` ones, are mapped while the sort runs.
    """
    n = xyz.shape[0]
    bits = max(1, int(n - 1).bit_length())
    shift = max(0, key_bits + bits - 63)
    index = np.int32 if n < 2 ** 31 else np.int64
    if shift > MAX_RUN_BITS:
        keys = np.empty(n, dtype=np.int64)
        pack_cells(xyz, origin, fine, 0, 0, keys)
        order = np.argsort(keys, kind="stable").astype(index)
        if not local:
            return order, keys[order], gather_rows(xyz, order)
        points = empty((3, n), np.float32)
        _take_rows(xyz, order, origin, points.T)
        return order, keys[order], points
    # the sorted values become the keys in place; the indices go to an array of half their width
    keys = empty(n, np.int64)
    pack_cells(xyz, origin, fine, shift, bits, keys)
    order = empty(n, index)
    points = empty((3, n), np.float32) if local else empty((n, 3), np.float64)
    if n >= PAGE_IN_POINTS:
        # numpy's sort runs on one core: the other maps the gather's arrays meanwhile, so that
        # the gather's first writes do not fault
        with ThreadPoolExecutor(1) as pool:
            paged = pool.submit(map_now, [order, points, *warm])
            keys.sort()
            paged.result()
    else:
        keys.sort()
    _gather(xyz, origin, fine, keys, shift, bits, order, points.T if local else points,
            origin if local else np.zeros(3))
    if shift:
        _order_runs(shift, order, keys, points.T if local else points)
    return order, keys, points

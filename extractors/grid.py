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

import ctypes
import mmap
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numba as nb
import numpy as np
from llvmlite import binding as llvm
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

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


@nb.njit(cache=True)
def empty(shape, dtype):
    """``np.empty`` from numba's allocator: numpy advises transparent huge pages for arrays of
    4 MB and more, and where another program has fragmented memory the kernel compacts it on
    their first touch (0.2 to 0.6 s of system time per normals call on this VM after Open3D
    ran, against 0.1 to 0.2 s with plain pages; one-off)."""
    return np.empty(shape, dtype)


@nb.njit(cache=True)
def zeros(shape, dtype):
    """``np.zeros`` from numba's allocator (see :func:`empty`)."""
    return np.zeros(shape, dtype)


@nb.njit(cache=True, nogil=True)
def _touch_pages(a):
    """Write a byte on every 4 KB page of ``a``: the kernel maps them now."""
    for i in range(0, a.shape[0], 4096):
        a[i] = 0


# madvise(2) advice that maps a range for writing in one call (Linux 5.14 and later)
MADV_POPULATE_WRITE = 23
try:
    _libc = ctypes.CDLL(None, use_errno=True)
    _libc.madvise.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int]
except (OSError, AttributeError):
    _libc = None


def map_now(arrays) -> None:
    """Map every page of fresh arrays now, so that their first writes do not fault: one madvise
    each where the kernel has MADV_POPULATE_WRITE (80 MB in 0.017-0.029 s against 0.029-0.044 s
    for a write per page, one-off), else a write per page. Their contents are not kept (a byte
    a page may be zeroed). The mapping itself runs without the GIL, so a thread can do it while
    numpy sorts."""
    page = mmap.PAGESIZE
    for a in arrays:
        if not a.flags.c_contiguous:
            raise ValueError("only contiguous arrays can be mapped in place")
        flat = a.reshape(-1).view(np.uint8)
        if flat.size == 0:
            continue
        start = -(-flat.ctypes.data // page) * page
        stop = (flat.ctypes.data + flat.size) // page * page
        if _libc is not None and stop > start and _libc.madvise(start, stop - start, MADV_POPULATE_WRITE) == 0:
            if start > flat.ctypes.data:
                flat[0] = 0     # the partial first page
            continue
        _touch_pages(flat)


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
    """``src[idx]`` for an (n, 3) array, as float64, in parallel (numpy's fancy indexing is serial)."""
    out = np.empty((idx.shape[0], 3), dtype=np.float64)
    _take_rows(src, idx, np.zeros(3), out)
    return out


@nb.njit(cache=True, parallel=True)
def sorted_runs(keys, shift):
    """Start of each run of equal ``keys >> shift`` in a sorted key array (plus the end)."""
    n = keys.shape[0]
    nchunk = max(1, min(64, n // 4096))
    step = (n + nchunk - 1) // nchunk
    per = np.zeros(nchunk + 1, dtype=np.int64)
    for ch in nb.prange(nchunk):
        a = ch * step
        b = min(n, a + step)
        count = np.int64(a == 0 and b > 0)     # the first key starts a run
        for i in range(max(a, 1), b):
            count += (keys[i] >> shift) != (keys[i - 1] >> shift)
        per[ch + 1] = count
    off = np.cumsum(per)
    count = off[nchunk]
    starts = np.empty(count + 1, dtype=np.int64)
    cells = np.empty(count, dtype=np.int64)
    for ch in nb.prange(nchunk):
        a = ch * step
        b = min(n, a + step)
        r = off[ch]
        if a == 0 and b > 0:
            starts[0] = 0
            cells[0] = keys[0] >> shift
            r = 1
        prev = keys[max(a, 1) - 1] >> shift if b > a else 0
        for i in range(max(a, 1), b):
            cur = keys[i] >> shift
            if cur != prev:     # the last key in a register: reading keys[i - 1] again is 2.6x slower
                starts[r] = i
                cells[r] = cur
                r += 1
            prev = cur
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
def _hash_get(table_keys, table_vals, key):
    mask = table_keys.shape[0] - 1
    s = _slot(key, mask)
    while True:
        k = table_keys[s]
        if k == key:
            return table_vals[s]
        if k == -1:
            return -1
        s = (s + 1) & mask


# Cells are found through bricks of 4 x 4 x 4 cells (the Morton key without its low BRICK_BITS):
# a hash table of the occupied bricks, and per brick a dense table of its 64 cells. The 26
# neighbours of a cell mostly share its brick, so a search reads a few cache lines instead of
# probing a hash table of every cell once per neighbour (5M-point scan, one core: the normals'
# search 1.35-1.43 s -> 1.16-1.18 s, one-off).
BRICK_BITS = 6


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
    """Position of cell (x, y, z) in its brick's table: the low 2 bits of each axis, interleaved."""
    return (x & 1) | ((y & 1) << 1) | ((z & 1) << 2) | ((x & 2) << 2) | ((y & 2) << 3) | ((z & 2) << 4)


@nb.njit(cache=True, inline="always")
def brick_of(bricks, bx, by, bz, obx, oby, obz, brick_keys, brick_vals):
    """Index of brick (bx, by, bz) next to brick (obx, oby, obz), looked up once and kept in ``bricks``
    (27 entries, -2 until looked up)."""
    t = (bx - obx + 1) * 9 + (by - oby + 1) * 3 + (bz - obz + 1)
    b = bricks[t]
    if b == -2:
        b = _hash_get(brick_keys, brick_vals, morton(bx, by, bz))
        bricks[t] = b
    return b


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
            prev = keys[a] >> shift
            for i in range(a + 1, b):
                cur = keys[i] >> shift
                if cur != prev:
                    end[r] = i
                    r += 1
                    cells[r] = cur
                    begin[r] = i
                prev = cur
            end[r] = b
    return cells, begin, end


@nb.njit(cache=True, inline="always")
def block_cells(cx, cy, cz, brick_keys, brick_vals, brick_cells, bricks, out):
    """Indices of the 27 cells of the 3x3x3 block around cell (cx, cy, cz), -1 where empty, in
    (dx, dy, dz) order (the cell itself is out[13]).

    ``bricks`` caches the bricks next to the cell's own (27 entries, -2 until looked up): the
    caller resets it when the own brick changes, so consecutive cells share the lookups.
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
    """Indices of the occupied cells of the 3x3x3 block around cell ``key`` (itself first); returns how many.

    ``bricks`` and ``out`` are scratch space of 27 entries.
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
    """``order`` (a stable argsort of ``keys``) and ``keys[order]``, faster than numpy's argsort
    when they fit.

    numpy sorts int64 values with SIMD several times faster than it argsorts
    them (5M keys: 0.05 s against 0.16 s in a one-off timing), so when a key and the point index
    fit in 63 bits together the index goes into the low bits of the values
    sorted; otherwise a stable ``np.argsort``. Ties keep the input order either way.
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
def _cell_key(xyz, i, origin, inv):
    return morton(np.int64((xyz[i, 0] - origin[0]) * inv), np.int64((xyz[i, 1] - origin[1]) * inv),
                  np.int64((xyz[i, 2] - origin[2]) * inv))


@nb.njit(cache=True, parallel=True)
def _pack_cells(xyz, origin, fine, shift, bits, out):
    """Each point's key without its low ``shift`` bits, with the point index in the low ``bits`` (0: none)."""
    inv = 1.0 / fine
    for i in nb.prange(xyz.shape[0]):
        out[i] = ((_cell_key(xyz, i, origin, inv) >> shift) << bits) | (i * np.int64(bits > 0))


@intrinsic
def _pdep(typingctx, src, mask):
    """BMI2's parallel bit deposit: the low bits of ``src`` spread to the set bits of ``mask``."""
    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.IntType(64), [ir.IntType(64), ir.IntType(64)])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.x86.bmi.pdep.64")
        return builder.call(fn, args)
    return types.int64(types.int64, types.int64), codegen


def _has_fast_pdep() -> bool:
    """Whether numba compiles for this CPU and the CPU deposits bits in one instruction (BMI2;
    AMD before Zen 3 runs it in microcode, hundreds of cycles)."""
    if nb.config.CPU_NAME not in (None, "host"):
        return False
    name = llvm.get_host_cpu_name()
    return bool(llvm.get_host_cpu_features().get("bmi2", False)) and not name.startswith(
        ("znver1", "znver2", "bdver", "btver"))


FAST_PDEP = _has_fast_pdep()
_AXIS_BITS = 0x1249249249249249     # every third bit: where one axis goes in a Morton key


@nb.njit(cache=True, parallel=True)
def _pack_cells_pdep(xyz, origin, fine, shift, bits, out):
    """:func:`_pack_cells` with the Morton key from three bit deposits (one instruction an axis)."""
    inv = 1.0 / fine
    m = np.int64(_AXIS_BITS)
    for i in nb.prange(xyz.shape[0]):
        key = (_pdep(np.int64((xyz[i, 0] - origin[0]) * inv), m)
               | (_pdep(np.int64((xyz[i, 1] - origin[1]) * inv), m) << 1)
               | (_pdep(np.int64((xyz[i, 2] - origin[2]) * inv), m) << 2))
        out[i] = ((key >> shift) << bits) | (i * np.int64(bits > 0))


def pack_cells(xyz, origin, fine, shift, bits, out):
    """Each point's Morton key of cells of edge ``fine`` without its low ``shift`` bits, with the
    point index in the low ``bits`` (0: none), into ``out``."""
    (_pack_cells_pdep if FAST_PDEP else _pack_cells)(xyz, origin, fine, shift, bits, out)


# _spread of 0..7
_SPREAD3 = np.array([0, 1, 8, 9, 64, 65, 72, 73], dtype=np.int64)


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
    bits, as packed by :func:`_pack_cells`): the indices go to ``order``, the full sorted keys
    replace the values, and the sorted points less ``sub`` go to ``rows`` ((n, 3): float64
    rows, or the transposed view of float32 columns)."""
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


@nb.njit(cache=True, parallel=True)
def _order_runs(shift, order, keys, points):
    """Put each run of equal ``keys >> shift`` (sorted by those high bits only, ties in input
    order) in full key order, ties in input order, in place: short runs (the usual few points)
    by insertion, longer ones by a counting sort of their low key bits (5M scan, one-off:
    0.035-0.052 s with a comparison sort for runs over 32 points, 0.022-0.026 s so). ``points``
    is (n, 3): rows, or the transposed view of columns."""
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
            r0 = r1


# Clouds from this size on page in the gather's arrays during the sort.
PAGE_IN_POINTS = 1 << 20

# Key bits left out of the value sort at most (each run of up to 2**9 cells is ordered after
# it); more, and the grid takes a stable argsort of the keys.
MAX_RUN_BITS = 9


def _sorted_points(xyz: np.ndarray, origin: np.ndarray, fine: float, key_bits: int, local: bool = False,
                   warm=()):
    """The points in Morton order of their cells of edge ``fine``: ``order`` (a stable argsort
    of the keys; int32 below 2**31 points), the sorted keys and points (float32 offsets from ``origin`` when ``local``).

    numpy sorts int64 values with SIMD several times faster than it argsorts
    them, so the point index goes into the values' low bits and as many of the
    keys' high bits as fit above it; the runs of equal high bits (a few points)
    are then put in full key order. Local points come as columns (3, n). No array
    of unsorted keys is kept: fresh memory costs page faults. The gather's arrays, and the
    caller's ``warm`` ones, are mapped while the sort runs.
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
        # numpy's sort runs on one core: the other maps the gather's arrays meanwhile (every fresh
        # page costs a fault; one-off, right after an Open3D run: 1.08-1.13 -> 1.01-1.07 s per
        # normals call on the 5M scan)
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


@dataclass
class Level:
    """The cells of one grid level: Morton keys, their point ranges [begin, end) in the sorted
    points, and the tables that find a cell from its key (see :func:`block_cells`)."""

    size: float
    shift: int
    cells: np.ndarray
    begin: np.ndarray
    end: np.ndarray
    brick_keys: np.ndarray
    brick_vals: np.ndarray
    brick_cells: np.ndarray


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
    local : bool
        Keep the sorted points as float32 offsets from ``origin``, in columns
        (``local``, shape (3, n): half the memory, about 10 um of rounding over a
        150 m scene) instead of float64 coordinates (``points``). Searches that
        only need neighbour offsets read half the bytes, a vector at a time.
    warm : sequence of arrays
        Fresh arrays of the caller's to map while numpy sorts on one core
        (clouds of ``PAGE_IN_POINTS`` and more): their first writes then do not
        fault.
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

"""The normals' neighbourhood search at one grid level, and the PCA of each neighbourhood.

For each cell the points of the 3x3x3 block around it are the candidates
(:mod:`~extractors.preprocess.candidates`). Each point's neighbourhood is the
candidates within the distance that holds about ``max_neighbours`` of them (at
most the radius; the point itself included), found by one interpolation step
from the distance of the last point resolved before it (on a surface the
count grows with the squared distance). Its normal is the eigenvector of the
smallest eigenvalue of their covariance. A point whose neighbourhood may
reach past the block is left for the next coarser level.
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

from ..grid import demorton
from .candidates import _block_runs, _copy_runs, _pad, _stride
from .eigen import _eig3, _eig3_batch
from .levels import CELL_PER_KTH

# Cells per parallel work item.
CHUNK = 32

# Candidates a block offers each point at most at the level chosen for the point; beyond it every
# stride-th one is kept: a pile of points on one spot would make the search quadratic in the pile.
# Levels are chosen for about 135 candidates a block, so only such a pile reaches it. The few
# points left over for a coarser level keep every candidate: its blocks hold thousands in dense
# parts, and a subsample would change their neighbourhoods.
MAX_CANDIDATES = 4096


class Settings(NamedTuple):
    """The scalar settings of one level's search (see :func:`~extractors.preprocess.estimate_normals`)."""

    radius: float               # the largest distance of a neighbour
    kmax: int                   # neighbours wanted, the point itself included
    min_nn: int                 # fewer neighbours: no normal
    degenerate_ratio: float     # middle eigenvalue at most this fraction of the largest: no normal
    final: bool                 # level 0: there is no coarser level, and its blocks hold the radius
    level: int                  # the level searched
    max_candidates: int         # see MAX_CANDIDATES


class Orientation(NamedTuple):
    """Where normals point: toward each point's scanner (``use_origins``), else upward."""

    origins: np.ndarray         # (s, 3) float64 scanner positions, in the grid's frame
    scanner: np.ndarray         # (n,) int64 each input point's row in ``origins`` (or (1,) unused)
    use_origins: bool


class Outputs(NamedTuple):
    """The per-point results, written at each point's input index."""

    normals: np.ndarray         # (n, 3) float32
    curvature: np.ndarray       # (n,) float32
    planarity: np.ndarray       # (n,) float32
    neighbours: np.ndarray      # (n,) int32
    valid: np.ndarray           # (n,) bool


@nb.njit(cache=True, parallel=True, error_model="numpy", fastmath=True)
def _normals_at_level(local, lv, todo, resolved, order, point_level, out, orient, cfg):
    """Normals for the points not yet ``resolved`` of the level cells ``todo``, in chunks of
    :data:`CHUNK` cells on every core; a chunk's points are searched two at a time and their
    covariances solved together.

    ``local`` holds the sorted points as float32 offsets from the grid origin
    (:class:`~extractors.grid.MortonGrid` with ``local``), ``lv`` is the grid
    level searched (a :class:`~extractors.grid.morton_grid.Level`), ``order``
    the input index of each sorted point and ``point_level`` the level each
    sorted point starts at; ``out``, ``orient`` and ``cfg`` are
    :class:`Outputs`, :class:`Orientation` and :class:`Settings`.
    """
    # Kept whole (over 80 lines): a chunk's search is the parallel loop's body, not a call of its
    # own, which takes a quarter longer (numba compiles the body with its arrays declared
    # unaliased). Inside that body numba mishandles tuples of arrays built there and writes
    # through a named tuple's fields (numba issue 7135), so each scratch array is a variable of
    # its own (one assignment a line) and the outputs are written by index.
    r2 = np.float32(cfg.radius * cfg.radius)
    nchunk = (todo.shape[0] + CHUNK - 1) // CHUNK
    for ch in nb.prange(nchunk):
        cells = todo[ch * CHUNK:min((ch + 1) * CHUNK, todo.shape[0])]
        # scratch buffers live for a chunk of cells: allocating per cell costs more than the search
        cap = 256
        qx = _f32(cap)      # the candidates' offsets and squared norms
        qy = _f32(cap)
        qz = _f32(cap)
        qq = _f32(cap)
        rs = _i64(27)       # the point ranges of the block's cells
        re = _i64(27)
        bricks = _i64(27)
        block = _i64(27)
        # the two points searched together: offsets from the cell centre, whether the block
        # holds their whole radius, the squared distance it holds, the one their count starts
        # from, and the count
        bx = _f32(2)
        by = _f32(2)
        bz = _f32(2)
        bcpl = np.empty(2, dtype=np.bool_)
        bl = _f32(2)
        bt = _f32(2)
        bc = np.empty(2, dtype=np.int32)
        own = (np.int64(-1), np.int64(-1), np.int64(-1))     # no brick yet
        npts = _chunk_points(lv, cells)
        # the covariances (rows a00, a01, a02, a11, a12, a22), their eigen-solutions, the flags of
        # those to solve again, their sorted indices and neighbour counts
        cov = np.empty((6, npts))
        res = np.empty((6, npts))
        bad = np.empty(npts, dtype=np.bool_)
        widx = _i64(npts)   # the cell's points not yet resolved
        owner = _i64(npts)
        nuse = _i64(npts)
        ne = 0
        # first guess of the k-th neighbour distance: levels are chosen so that cells are
        # CELL_PER_KTH times it; later points start from the last one resolved (in this chunk's
        # cells, which are mostly neighbours)
        rho2 = np.float32((lv.size / CELL_PER_KTH) ** 2)
        for w in range(cells.shape[0]):
            c = cells[w]
            cx, cy, cz = demorton(lv.cells[c])
            own = _keep_bricks(bricks, cx, cy, cz, own)
            centre = _cell_centre(cx, cy, cz, lv.size)
            m, total = _block_runs(lv, cx, cy, cz, bricks, block, rs, re)
            stride, total, padded = _stride(total, point_level[lv.begin[c]] == cfg.level, cfg.max_candidates)
            if padded + 8 > cap:
                cap = 2 * padded + 8
                qx = _f32(cap)
                qy = _f32(cap)
                qz = _f32(cap)
                qq = _f32(cap)
            _copy_runs(local, rs, re, m, stride, centre, qx, qy, qz)
            _pad(qx, qy, qz, qq, total, padded)
            nw = _unresolved(resolved, lv.begin[c], lv.end[c], widx)
            for b0 in range(0, nw, 2):
                nb2 = min(2, nw - b0)
                for k in range(2):
                    bx[k], by[k], bz[k], bcpl[k], bl[k], bt[k] = _start_point(
                        local, widx[b0 + min(k, nb2 - 1)], centre, rho2, r2, cfg)
                bc[0], bc[1] = _count_pair(qx, qy, qz, qq, padded, bx, by, bz, bt)
                for k in range(nb2):
                    i = widx[b0 + k]
                    t2 = _search_distance(bt[k], bc[k], bl[k], cfg.kmax)
                    sums = _moments(qx, qy, qz, qq, padded, bx[k], by[k], bz[k], t2)
                    if t2 >= bl[k] and sums[0] < cfg.kmax and not bcpl[k]:
                        continue  # more neighbours may lie outside the block: try a coarser level
                    rho2 = t2
                    use = int(sums[0] + 0.5)
                    resolved[i] = True
                    if use < 3:
                        _emit(i, order[i], (0.0, 0.0, 0.0, 0.0, 0.0, 1.0), use, local, out, orient, cfg)
                        continue
                    _push_covariance(cov, owner, nuse, ne, i, use, sums)
                    ne += 1
        # the chunk's covariances, solved together
        _eig3_batch(cov, ne, res, bad)
        _solve_flagged(cov, res, bad, ne)
        for t in range(ne):
            i = owner[t]
            _emit(i, order[i], (res[0, t], res[1, t], res[2, t], res[3, t], res[4, t], res[5, t]), nuse[t], local,
                  out, orient, cfg)


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _f32(n):
    return np.empty(n, dtype=np.float32)


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _i64(n):
    return np.empty(n, dtype=np.int64)


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _chunk_points(lv, cells):
    """How many points the ``cells`` of level ``lv`` hold."""
    npts = 0
    for w in range(cells.shape[0]):
        npts += lv.end[cells[w]] - lv.begin[cells[w]]
    return npts


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _keep_bricks(bricks, cx, cy, cz, own):
    """Keep the bricks looked up around brick ``own`` if cell (cx, cy, cz) lies in it, else forget
    them; the cell's brick. Consecutive cells in Morton order mostly share their brick."""
    obx = cx >> 2
    oby = cy >> 2
    obz = cz >> 2
    if obx != own[0] or oby != own[1] or obz != own[2]:
        for t in range(27):
            bricks[t] = -2
    return obx, oby, obz


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _cell_centre(cx, cy, cz, size):
    """The centre of cell (cx, cy, cz) in the grid frame (the points are float32 offsets from its
    origin), and the half edge of the block around it."""
    return (np.float32((cx + 0.5) * size), np.float32((cy + 0.5) * size), np.float32((cz + 0.5) * size),
            np.float32(1.5 * size))


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _unresolved(resolved, s0, s1, widx):
    """The sorted points s0 .. s1 - 1 not yet resolved, into ``widx``; how many."""
    nw = 0
    for i in range(s0, s1):
        if not resolved[i]:
            widx[nw] = i
            nw += 1
    return nw


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _start_point(local, i, centre, rho2, r2, cfg):
    """Sorted point ``i``'s offset from the cell centre, whether the block holds its whole
    radius, the squared distance the block holds around it, and the squared distance its
    count starts from."""
    ox, oy, oz, half = centre
    px = local[0, i] - ox
    py = local[1, i] - oy
    pz = local[2, i] - oz
    # every point outside the block is farther than g
    g = min(half - abs(px), half - abs(py), half - abs(pz))
    # the last level's cells are at least the radius: its blocks hold every neighbour
    # (g may round a hair below the radius in float32)
    complete = cfg.final or g >= cfg.radius
    lim2 = r2 if complete else np.float32(g) * np.float32(g)
    return px, py, pz, complete, lim2, min(rho2, lim2)


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _count_pair(qx, qy, qz, qq, total, bx, by, bz, bt):
    """How many candidates lie within each point's starting distance, both counted in one sweep
    over the candidates (each loaded once for both points).

    Pairs, not larger groups: every point of a group starts from the distance
    resolved before the group, and the staler that start, the farther the
    neighbourhood strays from the ``kmax`` nearest.
    """
    # |q - p|^2 < t as |q|^2 - 2 q.p < t - |p|^2: three fused multiply-adds a candidate
    x0, y0, z0 = np.float32(-2.0) * bx[0], np.float32(-2.0) * by[0], np.float32(-2.0) * bz[0]
    x1, y1, z1 = np.float32(-2.0) * bx[1], np.float32(-2.0) * by[1], np.float32(-2.0) * bz[1]
    u0 = bt[0] - (bx[0] * bx[0] + by[0] * by[0] + bz[0] * bz[0])
    u1 = bt[1] - (bx[1] * bx[1] + by[1] * by[1] + bz[1] * bz[1])
    n0 = np.int32(0)
    n1 = np.int32(0)
    for q in range(total):
        ax_ = qx[q]
        ay_ = qy[q]
        az_ = qz[q]
        a2 = qq[q]
        n0 += np.int32(a2 + ax_ * x0 + ay_ * y0 + az_ * z0 < u0)
        n1 += np.int32(a2 + ax_ * x1 + ay_ * y1 + az_ * z1 < u1)
    return n0, n1


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _search_distance(t0, c0, lim2, kmax):
    """The squared distance that holds about ``kmax`` candidates, from the ``c0`` within squared
    distance ``t0``: one interpolation step (the count grows with the squared distance on a
    surface), capped at ``lim2``, what the block holds."""
    if c0 == 0:
        return min(t0 * np.float32(4.0), lim2)
    return min(t0 * (np.float32(kmax) / np.float32(c0)), lim2)


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _moments(qx, qy, qz, qq, total, px, py, pz, t2):
    """Count, sums and sums of products of the candidates within squared distance ``t2`` of the
    point at (px, py, pz), about the cell centre (the covariance does not depend on the origin)."""
    sw = np.float32(0.0)
    sx = np.float32(0.0)
    sy = np.float32(0.0)
    sz = np.float32(0.0)
    sxx = np.float32(0.0)
    sxy = np.float32(0.0)
    sxz = np.float32(0.0)
    syy = np.float32(0.0)
    syz = np.float32(0.0)
    szz = np.float32(0.0)
    mx2 = np.float32(-2.0) * px
    my2 = np.float32(-2.0) * py
    mz2 = np.float32(-2.0) * pz
    u2 = t2 - (px * px + py * py + pz * pz)
    for q in range(total):
        ex = qx[q]
        ey = qy[q]
        ez = qz[q]
        if qq[q] + ex * mx2 + ey * my2 + ez * mz2 < u2:
            sw += np.float32(1.0)
            sx += ex
            sy += ey
            sz += ez
            sxx += ex * ex
            sxy += ex * ey
            sxz += ex * ez
            syy += ey * ey
            syz += ey * ez
            szz += ez * ez
    return sw, sx, sy, sz, sxx, sxy, sxz, syy, syz, szz


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _push_covariance(cov, owner, nuse, ne, i, use, sums):
    """The covariance of sorted point ``i``'s neighbourhood, from its :func:`_moments`, as entry ``ne``."""
    sw, sx, sy, sz, sxx, sxy, sxz, syy, syz, szz = sums
    fw = float(sw)
    mx = float(sx) / fw
    my = float(sy) / fw
    mz = float(sz) / fw
    iw = 1.0 / fw
    cov[0, ne] = (float(sxx) - mx * float(sx)) * iw
    cov[1, ne] = (float(sxy) - mx * float(sy)) * iw
    cov[2, ne] = (float(sxz) - mx * float(sz)) * iw
    cov[3, ne] = (float(syy) - my * float(sy)) * iw
    cov[4, ne] = (float(syz) - my * float(sz)) * iw
    cov[5, ne] = (float(szz) - mz * float(sz)) * iw
    owner[ne] = i
    nuse[ne] = use


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _solve_flagged(cov, res, bad, ne):
    """Solve again, one at a time (:func:`_eig3`), the covariances :func:`_eig3_batch` flagged."""
    for t in range(ne):
        if bad[t]:
            res[0, t], res[1, t], res[2, t], res[3, t], res[4, t], res[5, t] = _eig3(
                cov[0, t], cov[1, t], cov[2, t], cov[3, t], cov[4, t], cov[5, t])


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _emit(i, j, eig, use, local, out, orient, cfg):
    """Validity, curvature, planarity and orientation of sorted point ``i`` from its eigenvalues
    and smallest eigenvector ``eig``, written at input index ``j`` of ``out`` (by index: see
    :func:`_normals_at_level`)."""
    l0, l1, l2, nx, ny, nz = eig
    l0 = max(l0, 0.0)  # rounding can leave the smallest eigenvalue a hair below zero
    total = l0 + l1 + l2
    ok = use >= cfg.min_nn and l2 > 0 and l1 > cfg.degenerate_ratio * l2
    if orient.use_origins:
        k = orient.scanner[j]
        flip = (nx * (orient.origins[k, 0] - local[0, i]) + ny * (orient.origins[k, 1] - local[1, i])
                + nz * (orient.origins[k, 2] - local[2, i])) < 0
    else:
        flip = nz < 0
    sgn = -1.0 if flip else 1.0
    if not ok:
        sgn = 0.0
    out[0][j, 0] = sgn * nx
    out[0][j, 1] = sgn * ny
    out[0][j, 2] = sgn * nz
    out[1][j] = l0 / total if total > 0 else 0.0
    out[2][j] = (l1 - l0) / l2 if l2 > 0 else 0.0
    out[3][j] = use
    out[4][j] = ok

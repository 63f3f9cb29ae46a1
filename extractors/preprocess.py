"""Preprocessing as in the paper: radius filter, PCA normals, and dropping points without a normal.

Both searches run on a :class:`~extractors.grid.MortonGrid` with numba on all
cores. The radius filter counts neighbours within ``radius`` in the 27 cells
around each point's cell and stops at ``min_neighbours``. Normals take, like
Open3D's hybrid search, the ``max_neighbours`` nearest points within
``radius`` (the point itself included) and use the eigenvector of the
smallest eigenvalue of their covariance; the grid level is chosen per region
so that a cell holds about as many points as the search needs, and the
search is exact (a point whose neighbourhood may reach past the searched
block is searched again at the next coarser level).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numba as nb
import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

from .grid import BRICK_BITS, MortonGrid, block_cells, bounds, demorton, empty, gather_rows, neighbour_cells, zeros
from .params import PreprocessParams

# ---------------------------------------------------------------------------
# Radius filter
# ---------------------------------------------------------------------------

@nb.njit(cache=True, parallel=True, error_model="numpy", fastmath=True)
def _radius_keep(points, cells, begin, end, brk, brv, brick_cells, radius, k, keep):
    r2 = radius * radius
    ncell = cells.shape[0]
    for c in nb.prange(ncell):
        nb_cells = np.empty(27, dtype=np.int64)
        bricks = np.empty(27, dtype=np.int64)
        # own cell first: most points stop there
        m = neighbour_cells(cells[c], brk, brv, brick_cells, bricks, nb_cells)
        rs = begin[nb_cells[:m]]
        re = end[nb_cells[:m]]
        for i in range(begin[c], end[c]):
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
    """Boolean mask of the points that have at least ``min_neighbours`` other points within ``radius``.

    Distances are compared strictly (``d < radius``), as Open3D's
    ``remove_radius_outlier(nb_points, radius)`` does, so both keep exactly the same points.

    Examples
    --------
    >>> import numpy as np
    >>> pts = np.array([[0, 0, 0], [0.1, 0, 0], [5, 5, 5]], float)
    >>> radius_filter(pts, radius=0.3, min_neighbours=1).tolist()
    [True, True, False]
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    if len(xyz) == 0:
        return np.zeros(0, dtype=bool)
    grid = grid if grid is not None and grid.cell_size >= radius else MortonGrid(xyz, radius, depth=0)
    lvl = grid.level(0)
    keep = np.zeros(grid.n, dtype=np.bool_)
    # the kernel counts the point itself, hence + 1
    _radius_keep(grid.points, lvl.cells, lvl.begin, lvl.end, lvl.brick_keys, lvl.brick_vals, lvl.brick_cells,
                 float(radius),
                 int(min_neighbours) + 1, keep)
    return grid.unsort(keep)


# ---------------------------------------------------------------------------
# PCA normals
# ---------------------------------------------------------------------------

@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _eig3(a00, a01, a02, a11, a12, a22):
    """Eigenvalues (ascending) of a symmetric 3x3 matrix and the unit eigenvector of the smallest."""
    scale = max(abs(a00), abs(a01), abs(a02), abs(a11), abs(a12), abs(a22))
    if scale <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 1.0
    a00 /= scale
    a01 /= scale
    a02 /= scale
    a11 /= scale
    a12 /= scale
    a22 /= scale
    # smallest root of the characteristic polynomial by Newton's method from 0: on [0, lmin]
    # the cubic is concave and increasing, so the steps rise monotonically to lmin, in a
    # few steps when lmin is well apart (a surface); four times cheaper than acos and cos
    c2 = a00 + a11 + a22
    c1 = a00 * a11 - a01 * a01 + a00 * a22 - a02 * a02 + a11 * a22 - a12 * a12
    c0 = a00 * (a11 * a22 - a12 * a12) - a01 * (a01 * a22 - a12 * a02) + a02 * (a01 * a12 - a11 * a02)
    lmin = 0.0
    converged = False
    for _ in range(24):
        dp = (3.0 * lmin - 2.0 * c2) * lmin + c1
        if dp <= 0.0:
            break
        step = (((lmin - c2) * lmin + c1) * lmin - c0) / dp
        lmin -= step
        if abs(step) <= 1e-13 * c2:
            converged = True
            break
    if converged:
        # the other two from their sum and product
        ssum = c2 - lmin
        prod = c1 - lmin * ssum
        disc = math.sqrt(max(ssum * ssum - 4.0 * prod, 0.0))
        lmax = 0.5 * (ssum + disc)
        lmid = 0.5 * (ssum - disc)
    else:
        # nearly repeated smallest roots (an isotropic blob): the closed trigonometric form
        q = c2 / 3.0
        b00 = a00 - q
        b11 = a11 - q
        b22 = a22 - q
        p2 = b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * (a01 * a01 + a02 * a02 + a12 * a12)
        p = math.sqrt(p2 / 6.0)
        if p < 1e-300:
            return q * scale, q * scale, q * scale, 0.0, 0.0, 1.0
        d00 = b00 / p
        d11 = b11 / p
        d22 = b22 / p
        d01 = a01 / p
        d02 = a02 / p
        d12 = a12 / p
        det = (d00 * (d11 * d22 - d12 * d12) - d01 * (d01 * d22 - d12 * d02) + d02 * (d01 * d12 - d11 * d02))
        r = min(max(det / 2.0, -1.0), 1.0)
        phi = math.acos(r) / 3.0
        lmax = q + 2.0 * p * math.cos(phi)
        lmin = q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0)
        lmid = 3.0 * q - lmax - lmin
    # eigenvector of lmin: the largest cross product of two rows of (A - lmin I)
    r0x, r0y, r0z = a00 - lmin, a01, a02
    r1x, r1y, r1z = a01, a11 - lmin, a12
    r2x, r2y, r2z = a02, a12, a22 - lmin
    e0x, e0y, e0z = r0y * r1z - r0z * r1y, r0z * r1x - r0x * r1z, r0x * r1y - r0y * r1x
    e1x, e1y, e1z = r0y * r2z - r0z * r2y, r0z * r2x - r0x * r2z, r0x * r2y - r0y * r2x
    e2x, e2y, e2z = r1y * r2z - r1z * r2y, r1z * r2x - r1x * r2z, r1x * r2y - r1y * r2x
    d0 = e0x * e0x + e0y * e0y + e0z * e0z
    d1 = e1x * e1x + e1y * e1y + e1z * e1z
    d2 = e2x * e2x + e2y * e2y + e2z * e2z
    if d0 >= d1 and d0 >= d2:
        nx, ny, nz, d = e0x, e0y, e0z, d0
    elif d1 >= d2:
        nx, ny, nz, d = e1x, e1y, e1z, d1
    else:
        nx, ny, nz, d = e2x, e2y, e2z, d2
    if d <= 0.0:
        return lmin * scale, lmid * scale, lmax * scale, 0.0, 0.0, 1.0
    inv = 1.0 / math.sqrt(d)
    return lmin * scale, lmid * scale, lmax * scale, nx * inv, ny * inv, nz * inv


@nb.njit(cache=True, error_model="numpy", fastmath=True)
def _eig3_batch(cov, n, out, bad):
    """:func:`_eig3` for ``n`` matrices at once, written so that LLVM vectorises across them.

    ``cov`` rows are a00, a01, a02, a11, a12, a22; ``out`` rows receive the three
    eigenvalues and the unit eigenvector of the smallest. A fixed number of
    Newton steps and selects instead of branches let one SIMD lane handle each
    matrix (14 ns against 68 ns per matrix in a one-off micro-benchmark); ``bad`` flags
    the few whose smallest root did not converge, for :func:`_eig3`.
    """
    c00 = cov[0]
    c01 = cov[1]
    c02 = cov[2]
    c11 = cov[3]
    c12 = cov[4]
    c22 = cov[5]
    l0 = out[0]
    l1 = out[1]
    l2 = out[2]
    v0 = out[3]
    v1 = out[4]
    v2 = out[5]
    for t in range(n):
        a00 = c00[t]
        a01 = c01[t]
        a02 = c02[t]
        a11 = c11[t]
        a12 = c12[t]
        a22 = c22[t]
        m1 = abs(a00) if abs(a00) > abs(a01) else abs(a01)
        m2 = abs(a02) if abs(a02) > abs(a11) else abs(a11)
        m3 = abs(a12) if abs(a12) > abs(a22) else abs(a22)
        scale = m1 if m1 > m2 else m2
        scale = scale if scale > m3 else m3
        inv = 1.0 / (scale + 1e-300)
        a00 *= inv
        a01 *= inv
        a02 *= inv
        a11 *= inv
        a12 *= inv
        a22 *= inv
        c2 = a00 + a11 + a22
        c1 = a00 * a11 - a01 * a01 + a00 * a22 - a02 * a02 + a11 * a22 - a12 * a12
        c0 = a00 * (a11 * a22 - a12 * a12) - a01 * (a01 * a22 - a12 * a02) + a02 * (a01 * a12 - a11 * a02)
        lmin = 0.0
        step = 1.0
        dp = 1.0
        for _ in range(NEWTON_STEPS):
            dp = (3.0 * lmin - 2.0 * c2) * lmin + c1
            f = ((lmin - c2) * lmin + c1) * lmin - c0
            step = f / (dp if dp > 0.0 else 1.0)
            step = step if dp > 0.0 else 0.0
            lmin -= step
        ssum = c2 - lmin
        prod = c1 - lmin * ssum
        dd = ssum * ssum - 4.0 * prod
        disc = math.sqrt(dd if dd > 0.0 else 0.0)
        r0x = a00 - lmin
        r1y = a11 - lmin
        r2z = a22 - lmin
        e0x = a01 * a12 - a02 * r1y
        e0y = a02 * a01 - r0x * a12
        e0z = r0x * r1y - a01 * a01
        e1x = a01 * r2z - a02 * a12
        e1y = a02 * a02 - r0x * r2z
        e1z = r0x * a12 - a01 * a02
        e2x = r1y * r2z - a12 * a12
        e2y = a12 * a02 - a01 * r2z
        e2z = a01 * a12 - r1y * a02
        d0 = e0x * e0x + e0y * e0y + e0z * e0z
        d1 = e1x * e1x + e1y * e1y + e1z * e1z
        d2 = e2x * e2x + e2y * e2y + e2z * e2z
        first = d0 >= d1
        nx = e0x if first else e1x
        ny = e0y if first else e1y
        nz = e0z if first else e1z
        d = d0 if first else d1
        third = d2 > d
        nx = e2x if third else nx
        ny = e2y if third else ny
        nz = e2z if third else nz
        d = d2 if third else d
        s = 1.0 / math.sqrt(d + 1e-300)
        v0[t] = nx * s
        v1[t] = ny * s
        v2[t] = nz * s
        l0[t] = lmin * scale
        l1[t] = 0.5 * (ssum - disc) * scale
        l2[t] = 0.5 * (ssum + disc) * scale
        ok = (dp > 0.0) & (abs(step) <= 1e-10 * c2) & (d > 1e-200)
        bad[t] = not ok


@intrinsic
def _sub8(typingctx, src, row, start, dst, at, off):
    """``dst[at:at + 8] = src[row, start:start + 8] - off`` as one 8-wide vector (float32; no
    bounds checks). numba leaves LLVM's SLP vectoriser off, and its loop vectoriser will not
    take 8 iterations with possibly aliasing arrays."""
    def codegen(context, builder, sig, args):
        s_ary = context.make_array(sig.args[0])(context, builder, args[0])
        d_ary = context.make_array(sig.args[3])(context, builder, args[3])
        row_len = builder.extract_value(s_ary.shape, 1)
        first = builder.add(builder.mul(args[1], row_len), args[2])
        vec = ir.VectorType(ir.FloatType(), 8)
        src_ptr = builder.bitcast(builder.gep(s_ary.data, [first]), vec.as_pointer())
        dst_ptr = builder.bitcast(builder.gep(d_ary.data, [args[4]]), vec.as_pointer())
        lane = builder.insert_element(ir.Constant(vec, ir.Undefined), args[5], ir.Constant(ir.IntType(32), 0))
        splat = builder.shuffle_vector(lane, ir.Constant(vec, ir.Undefined),
                                       ir.Constant(ir.VectorType(ir.IntType(32), 8), [0] * 8))
        builder.store(builder.fsub(builder.load(src_ptr, align=4), splat), dst_ptr, align=4)
        return context.get_dummy_value()
    if not (isinstance(src, types.Array) and src.dtype == types.float32 and src.ndim == 2 and src.layout == "C"
            and isinstance(dst, types.Array) and dst.dtype == types.float32 and dst.ndim == 1
            and dst.layout == "C" and off == types.float32):
        return None
    return types.void(src, types.intp, types.intp, dst, types.intp, types.float32), codegen


# Newton steps from 0 in :func:`_eig3_batch`; a surface's smallest root converges in 3 to 5.
NEWTON_STEPS = 8


@nb.njit(cache=True, parallel=True, error_model="numpy", fastmath=True)
def _normals_at_level(local, cells, begin, end, brk, brv, brick_cells, size, todo_cells, radius, kmax,
                      final, resolved, order, min_nn, degenerate_ratio, origins, scanner, use_origins,
                      out_n, out_curv, out_plan, out_nn, out_valid, point_level, level, max_candidates):
    """Normals for the points not yet ``resolved`` of the given level cells.

    ``local`` holds the sorted points as float32 offsets from the grid origin
    (:class:`MortonGrid` with ``local``); ``origins`` are in that frame too.
    For each cell the points of the 3x3x3 block around it are the candidates
    (copied once, as offsets from the cell centre, column by column so that the
    distance loops vectorise, with their squared norms, padded with far dummies
    to whole vectors). Each point's neighbourhood is every
    candidate within the radius that holds about ``kmax`` points, found by one
    interpolation step from the radius of the last point resolved before its
    pair (on a surface the count grows with the squared radius), capped at
    ``radius``; a block of more than ``max_candidates`` points, searched at
    the level chosen for its points (``point_level``), offers every stride-th
    of them only. A point is resolved
    when that neighbourhood cannot reach past the block; the rest wait for a
    coarser level (``final``: there is none, and the block holds the radius). The
    covariances of a chunk of cells are solved together by
    :func:`_eig3_batch`, and each result goes straight to the point's place in
    the input order (``order[i]``) through :func:`_emit`.
    """
    r2 = np.float32(radius * radius)
    npts_all = local.shape[1]
    nchunk = (todo_cells.shape[0] + CHUNK - 1) // CHUNK
    for ch in nb.prange(nchunk):
      # scratch buffers live for a chunk of cells: allocating per cell costs more than the search
      cap = 256
      qx = np.empty(cap, dtype=np.float32)
      qy = np.empty(cap, dtype=np.float32)
      qz = np.empty(cap, dtype=np.float32)
      qq = np.empty(cap, dtype=np.float32)
      rs = np.empty(27, dtype=np.int64)
      re = np.empty(27, dtype=np.int64)
      bx = np.empty(2, dtype=np.float32)
      by = np.empty(2, dtype=np.float32)
      bz = np.empty(2, dtype=np.float32)
      bcpl = np.empty(2, dtype=np.bool_)
      bl = np.empty(2, dtype=np.float32)
      bt = np.empty(2, dtype=np.float32)
      bc = np.empty(2, dtype=np.int32)
      bricks = np.empty(27, dtype=np.int64)
      block = np.empty(27, dtype=np.int64)
      pbx = np.int64(-1)   # no brick yet
      pby = np.int64(-1)
      pbz = np.int64(-1)
      npts = 0
      for w in range(ch * CHUNK, min((ch + 1) * CHUNK, todo_cells.shape[0])):
        npts += end[todo_cells[w]] - begin[todo_cells[w]]
      cov = np.empty((6, npts))
      res = np.empty((6, npts))
      bad = np.empty(npts, dtype=np.bool_)
      widx = np.empty(npts, dtype=np.int64)
      owner = np.empty(npts, dtype=np.int64)
      nuse = np.empty(npts, dtype=np.int64)
      ne = 0
      # first guess of the k-th neighbour distance: levels are chosen so that cells are
      # CELL_PER_KTH times it; later points start from the last one resolved (in this chunk's
      # cells, which are mostly neighbours)
      rho2 = np.float32((size / CELL_PER_KTH) ** 2)
      for w in range(ch * CHUNK, min((ch + 1) * CHUNK, todo_cells.shape[0])):
        c = todo_cells[w]
        s0 = begin[c]
        s1 = end[c]
        cx, cy, cz = demorton(cells[c])
        # consecutive cells in Morton order mostly share their brick and its neighbours: the
        # bricks found for the last cell are kept while the cell's own brick stays the same
        obx = cx >> 2
        oby = cy >> 2
        obz = cz >> 2
        if obx != pbx or oby != pby or obz != pbz:
            for t in range(27):
                bricks[t] = -2
            pbx = obx
            pby = oby
            pbz = obz
        block_cells(cx, cy, cz, brk, brv, brick_cells, bricks, block)
        m = 0
        total = 0
        for t in range(27):
            j = block[t]
            if j >= 0:
                rs[m] = begin[j]
                re[m] = end[j]
                total += end[j] - begin[j]
                m += 1
        # a block far denser than any scan (points piled on one spot) keeps every stride-th
        # candidate: the search stays linear where it would be quadratic in the pile
        stride = 1
        if total > max_candidates and point_level[s0] == level:
            stride = (total + max_candidates - 1) // max_candidates
        if stride > 1:
            total = (total + stride - 1) // stride
        padded = (total + 15) & ~15
        if padded + 8 > cap:
            cap = 2 * padded + 8
            qx = np.empty(cap, dtype=np.float32)
            qy = np.empty(cap, dtype=np.float32)
            qz = np.empty(cap, dtype=np.float32)
            qq = np.empty(cap, dtype=np.float32)
        # the cell centre, in the grid frame (the points are float32 offsets from its origin)
        ox = np.float32((cx + 0.5) * size)
        oy = np.float32((cy + 0.5) * size)
        oz = np.float32((cz + 0.5) * size)
        t = 0
        seen = 0
        for b in range(m):
            q0 = rs[b]
            run = re[b] - q0
            if stride > 1:
                for q in range(q0, q0 + run):
                    if seen % stride == 0:
                        qx[t] = local[0, q] - ox
                        qy[t] = local[1, q] - oy
                        qz[t] = local[2, q] - oz
                        t += 1
                    seen += 1
            elif q0 + run + 8 <= npts_all:
                # whole vectors of 8 read past the run's end; the next run (or the dummies)
                # overwrites what lands past it
                for c0 in range(0, run, 8):
                    _sub8(local, 0, q0 + c0, qx, t + c0, ox)
                    _sub8(local, 1, q0 + c0, qy, t + c0, oy)
                    _sub8(local, 2, q0 + c0, qz, t + c0, oz)
                t += run
            else:
                for u in range(run):
                    qx[t + u] = local[0, q0 + u] - ox
                    qy[t + u] = local[1, q0 + u] - oy
                    qz[t + u] = local[2, q0 + u] - oz
                t += run
        for q in range(total):
            qq[q] = qx[q] * qx[q] + qy[q] * qy[q] + qz[q] * qz[q]
        # far dummies fill the last vector: no scalar tail in the sweeps
        for q in range(total, padded):
            qx[q] = np.float32(1e15)
            qy[q] = np.float32(1e15)
            qz[q] = np.float32(1e15)
            qq[q] = np.float32(3e30)
        total = padded
        half = np.float32(1.5 * size)
        nw = 0
        for i in range(s0, s1):
            if not resolved[i]:
                widx[nw] = i
                nw += 1
        for b0 in range(0, nw, 2):
          # the radius holding ~kmax points: one interpolation step (count ~ d^2 on a surface)
          # from the last resolved point's radius, then sums over the points inside it. The
          # counts of two points are taken in one sweep over the candidates (loaded once; 9 % off
          # the kernel; four per sweep were as fast and farther from Open3D's normals, as more
          # points start from a stale radius); distances are recomputed in each pass
          nb2 = min(2, nw - b0)
          for k in range(2):
              i = widx[b0 + min(k, nb2 - 1)]
              bx[k] = local[0, i] - ox
              by[k] = local[1, i] - oy
              bz[k] = local[2, i] - oz
              # every point outside the block is farther than g
              g = min(half - abs(bx[k]), half - abs(by[k]), half - abs(bz[k]))
              # the last level's cells are at least the radius: its blocks hold every neighbour
              # (g may round a hair below the radius in float32)
              bcpl[k] = final or g >= radius
              bl[k] = r2 if bcpl[k] else np.float32(g) * np.float32(g)
              bt[k] = min(rho2, bl[k])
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
          bc[0] = n0
          bc[1] = n1
          for k in range(nb2):
            i = widx[b0 + k]
            px = bx[k]
            py = by[k]
            pz = bz[k]
            complete = bcpl[k]
            lim2 = bl[k]
            t0 = bt[k]
            c0 = bc[k]
            if c0 == 0:
                t2 = min(t0 * np.float32(4.0), lim2)
            else:
                t2 = min(t0 * (np.float32(kmax) / np.float32(c0)), lim2)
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
            # moments about the cell centre (the covariance does not depend on the origin)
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
            if t2 >= lim2 and sw < kmax and not complete:
                continue  # more neighbours may lie outside the block: try a coarser level
            rho2 = t2
            use = int(sw + 0.5)
            resolved[i] = True
            if use < 3:
                _emit(i, order[i], 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, use, local, min_nn, degenerate_ratio, origins,
                      scanner, use_origins, out_n, out_curv, out_plan, out_nn, out_valid)
                continue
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
            ne += 1
      # the chunk's covariances, solved together
      _eig3_batch(cov, ne, res, bad)
      for t in range(ne):
        if bad[t]:
            res[0, t], res[1, t], res[2, t], res[3, t], res[4, t], res[5, t] = _eig3(
                cov[0, t], cov[1, t], cov[2, t], cov[3, t], cov[4, t], cov[5, t])
        i = owner[t]
        _emit(i, order[i], res[0, t], res[1, t], res[2, t], res[3, t], res[4, t], res[5, t], nuse[t], local,
              min_nn, degenerate_ratio, origins, scanner, use_origins, out_n, out_curv, out_plan, out_nn, out_valid)


# Cells per parallel work item.
CHUNK = 32

# Candidates a block offers each point at most at the level chosen for the point; beyond it every
# stride-th one is kept. Levels are chosen for about 135 a block, so only a pile of points on
# one spot gets there (the 5M scan's and surface sample's normals are the same with it); 1.2M
# points on two spots took over 10 min without it, 1.7-1.8 s with it (one-off). The few points
# left over for a coarser level keep every candidate: its blocks hold thousands in dense parts,
# and a subsample would change their neighbourhoods.
MAX_CANDIDATES = 4096

# A grid cell this many times the k-th neighbour distance holds the neighbourhood of
# nearly every point of the cell in the 3x3x3 block around it (measured: 1.0 leaves ~20 %
# of points for a coarser level, 1.25 about 3 %).
CELL_PER_KTH = 1.25


@nb.njit(cache=True, parallel=True, error_model="numpy", fastmath=True)
def _choose_levels(cells, begin, end, brk, brv, brick_cells, cell_size, kmax, depth, out):
    # a surface of density sigma crossing the 3x3x3 block around a cell leaves ~ 9 sigma size^2
    # points in it (the block, not the cell, so that a surface lying on a cell face counts whole),
    # and the k-th neighbour lies at ~ sqrt(k / (pi sigma))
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
        block_cells(cx, cy, cz, brk, brv, brick_cells, bricks, block)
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
def _with_neighbours(cells, brk, brv, brick_cells, flags):
    """The flagged cells and their 26 neighbours."""
    n = cells.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    for ch in nb.prange((n + 255) // 256):
      nb_cells = np.empty(27, dtype=np.int64)
      bricks = np.empty(27, dtype=np.int64)
      for c in range(ch * 256, min(n, (ch + 1) * 256)):
        if flags[c]:
            m = neighbour_cells(cells[c], brk, brv, brick_cells, bricks, nb_cells)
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


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _emit(i, j, l0, l1, l2, nx, ny, nz, use, local, min_nn, degenerate_ratio, origins, scanner, use_origins,
          out_n, out_curv, out_plan, out_nn, out_valid):
    """Validity, curvature, planarity and orientation of sorted point ``i``, written at input index ``j``."""
    l0 = max(l0, 0.0)  # rounding can leave the smallest eigenvalue a hair below zero
    total = l0 + l1 + l2
    ok = use >= min_nn and l2 > 0 and l1 > degenerate_ratio * l2
    if use_origins:
        k = scanner[j]
        flip = (nx * (origins[k, 0] - local[0, i]) + ny * (origins[k, 1] - local[1, i])
                + nz * (origins[k, 2] - local[2, i])) < 0
    else:
        flip = nz < 0
    sgn = -1.0 if flip else 1.0
    if not ok:
        sgn = 0.0
    out_n[j, 0] = sgn * nx
    out_n[j, 1] = sgn * ny
    out_n[j, 2] = sgn * nz
    out_curv[j] = l0 / total if total > 0 else 0.0
    out_plan[j] = (l1 - l0) / l2 if l2 > 0 else 0.0
    out_nn[j] = use
    out_valid[j] = ok


@nb.njit(cache=True, parallel=True)
def _point_levels(begin0, end0, level_of_cell0, out):
    for c in nb.prange(level_of_cell0.shape[0]):
        for i in range(begin0[c], end0[c]):
            out[i] = level_of_cell0[c]


@dataclass
class Normals:
    """Per-point PCA results in the input order."""

    normals: np.ndarray        # (n, 3) float32, unit; zero where invalid
    curvature: np.ndarray      # (n,) float32, lambda_min / sum(lambda) ("surface variation")
    planarity: np.ndarray      # (n,) float32, (lambda_mid - lambda_min) / lambda_max
    neighbours: np.ndarray     # (n,) int32, neighbours used (the point itself included)
    valid: np.ndarray          # (n,) bool


def estimate_normals(xyz: np.ndarray, *, radius: float = 0.3, max_neighbours: int = 30,
                     min_neighbours: int = 3, degenerate_ratio: float = 1e-6,
                     origins: np.ndarray | None = None, scanner_index: np.ndarray | None = None,
                     depth: int = 6) -> Normals:
    """PCA normals from the ``max_neighbours`` nearest points within ``radius``.

    Normals point toward the scanner origin when ``origins`` is given (one row
    per scanner, with ``scanner_index`` naming each point's scanner), and
    upward (non-negative z) otherwise.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> plane = np.c_[rng.uniform(0, 1, (500, 2)), np.zeros(500)]
    >>> r = estimate_normals(plane, radius=0.2, max_neighbours=20)
    >>> bool(np.allclose(np.abs(r.normals[:, 2]), 1, atol=1e-6))
    True
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    n = len(xyz)
    if n == 0:
        return Normals(np.zeros((0, 3), np.float32), np.zeros(0, np.float32), np.zeros(0, np.float32),
                       np.zeros(0, np.int32), np.zeros(0, bool))
    out = Normals(empty((n, 3), np.float32), empty(n, np.float32), empty(n, np.float32), empty(n, np.int32),
                  empty(n, np.bool_))
    grid = MortonGrid(xyz, _tuned_cell_size(xyz, radius, max_neighbours), depth=depth, local=True,
                      warm=(out.normals, out.curvature, out.planarity, out.neighbours, out.valid))
    lvl0 = grid.level(0)
    level_of_cell0 = np.empty(len(lvl0.cells), dtype=np.int64)
    _choose_levels(lvl0.cells, lvl0.begin, lvl0.end, lvl0.brick_keys, lvl0.brick_vals, lvl0.brick_cells, grid.cell_size,
                   int(max_neighbours), grid.depth, level_of_cell0)
    # a fine cell's search block lies in its level-0 cell's block: a search at level l reads the
    # level-0 cells it searches and their neighbours only
    def near(flags):
        return np.flatnonzero(_with_neighbours(lvl0.cells, lvl0.brick_keys, lvl0.brick_vals, lvl0.brick_cells, flags))
    # each point starts at the level chosen for its level-0 cell
    point_level = empty(n, np.int8)
    _point_levels(lvl0.begin, lvl0.end, level_of_cell0, point_level)
    # points that start at each level or finer
    at_or_finer = np.cumsum(np.bincount(level_of_cell0, weights=lvl0.end - lvl0.begin,
                                        minlength=grid.depth + 1)[::-1])[::-1].astype(np.int64)
    use_origins = origins is not None
    o = np.zeros((1, 3)) if origins is None else np.asarray(origins, dtype=np.float64).reshape(-1, 3)
    if scanner_index is None:
        sc = np.zeros(n if use_origins else 1, dtype=np.int64)   # read per point only with origins
    else:
        sc = np.asarray(scanner_index, dtype=np.int64)
        if use_origins and (sc.min() < 0 or sc.max() >= len(o)):
            raise ValueError(f"scanner index out of range 0..{len(o) - 1}")
    o = o - grid.origin     # in the grid's frame, like its points
    resolved = zeros(n, np.bool_)
    done = 0
    # level 0 blocks reach past the radius, so every point resolves there at the latest
    for level in range(grid.depth, -1, -1):
        if at_or_finer[level] == done:
            continue    # every point that starts here or finer is resolved
        if level == 0:
            lv = lvl0
        else:
            lv = grid.level_within(level, near(_searched_cells(lvl0.begin, lvl0.end, level_of_cell0, level, resolved)))
        todo = _cells_to_search(lv.begin, lv.end, point_level, level, resolved)
        _normals_at_level(grid.local, lv.cells, lv.begin, lv.end, lv.brick_keys, lv.brick_vals, lv.brick_cells, lv.size,
                          todo, float(radius), int(max_neighbours), level == 0, resolved, grid.order,
                          int(min_neighbours), float(degenerate_ratio), o, sc, use_origins,
                          out.normals, out.curvature, out.planarity, out.neighbours, out.valid,
                          point_level, level, MAX_CANDIDATES)
        done = int(np.count_nonzero(resolved))
    return out


# ---------------------------------------------------------------------------
# The preprocessing stage
# ---------------------------------------------------------------------------

@dataclass
class PreprocessResult:
    """What :func:`preprocess` kept, with its normals, and a record of what it did."""

    keep: np.ndarray                 # (n_input,) bool: survived both filters
    normals: np.ndarray              # (n_kept, 3) float32
    curvature: np.ndarray            # (n_kept,)
    planarity: np.ndarray            # (n_kept,)
    params: PreprocessParams
    stats: dict = field(default_factory=dict)

    def kept_cloud(self, cloud):
        """The points of ``cloud`` that survived, with their normals, curvature and planarity."""
        kept = cloud.subset(self.keep)
        kept.normals = self.normals
        kept.extra = {**kept.extra, "curvature": self.curvature, "planarity": self.planarity}
        return kept


def preprocess(xyz: np.ndarray, params: PreprocessParams | None = None, *, origins=None,
               scanner_index=None) -> PreprocessResult:
    """Radius filter, PCA normals, then drop the points without a normal (the paper's two filtration steps)."""
    params = params or PreprocessParams()
    xyz = np.asarray(xyz, dtype=np.float64)
    t0 = time.perf_counter()
    keep1 = radius_filter(xyz, radius=params.filter_radius, min_neighbours=params.min_neighbours)
    t1 = time.perf_counter()
    idx = np.flatnonzero(keep1)
    sub_scanner = None if scanner_index is None else np.asarray(scanner_index)[idx]
    nrm = estimate_normals(gather_rows(xyz, idx), radius=params.normal_radius, max_neighbours=params.normal_neighbours,
                           min_neighbours=params.min_normal_neighbours, degenerate_ratio=params.degenerate_ratio,
                           origins=origins, scanner_index=sub_scanner)
    t2 = time.perf_counter()
    keep = np.zeros(len(xyz), dtype=bool)
    keep[idx[nrm.valid]] = True
    stats = {
        "input_points": int(len(xyz)),
        "after_radius_filter": int(keep1.sum()),
        "without_normal": int((~nrm.valid).sum()),
        "kept_points": int(keep.sum()),
        "radius_filter_seconds": round(t1 - t0, 3),
        "normals_seconds": round(t2 - t1, 3),
    }
    v = nrm.valid
    return PreprocessResult(keep, nrm.normals[v], nrm.curvature[v], nrm.planarity[v], params, stats)

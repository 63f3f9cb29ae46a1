"""The normals' neighbourhood search at one grid level, and the PCA of each neighbourhood.

For each cell the points of the 3x3x3 block around it are the candidates.
Each point's neighbourhood is the candidates within the distance that holds
about ``max_neighbours`` of them (at most the radius; the point itself
included), and its normal the eigenvector of the smallest eigenvalue of
their covariance. A point whose neighbourhood may reach past the block is
left for the next coarser level.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

from ..grid import block_cells, demorton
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


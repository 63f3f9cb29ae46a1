"""The candidates of a search block: the points of the 3x3x3 cells around a cell.

They are copied once per cell, as float32 offsets from the cell's centre,
column by column (so that the distance sweeps over them vectorise), with
their squared norms, and padded with far dummies to whole vectors of 16.
The helpers take the candidate columns as separate arrays, not bundled in a
tuple: they run inside numba's parallel loop, which mishandles tuples of
arrays built in its body.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

from ..grid import block_cells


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
def _block_runs(lv, cx, cy, cz, bricks, block, rs, re):
    """The point ranges [rs, re) of the occupied cells in the block around cell (cx, cy, cz) of
    level ``lv``: how many cells, and how many points in all."""
    block_cells(cx, cy, cz, lv.brick_keys, lv.brick_vals, lv.brick_cells, bricks, block)
    m = 0
    total = 0
    for t in range(27):
        j = block[t]
        if j >= 0:
            rs[m] = lv.begin[j]
            re[m] = lv.end[j]
            total += lv.end[j] - lv.begin[j]
            m += 1
    return m, total


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _stride(total, own_level, max_candidates):
    """Every how many-th of a block's ``total`` points is a candidate, how many that makes, and
    how many with the dummies that pad them to whole vectors of 16.

    A block far denser than any scan (points piled on one spot) keeps every
    stride-th candidate when searched at its points' own level: the search
    stays linear where it would be quadratic in the pile.
    """
    stride = 1
    if total > max_candidates and own_level:
        stride = (total + max_candidates - 1) // max_candidates
    if stride > 1:
        total = (total + stride - 1) // stride
    return stride, total, (total + 15) & ~15


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _copy_runs(local, rs, re, m, stride, centre, qx, qy, qz):
    """Copy every ``stride``-th point of the ``m`` ranges into (qx, qy, qz), less the cell centre."""
    ox, oy, oz, _ = centre
    npts_all = local.shape[1]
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


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _pad(qx, qy, qz, qq, total, padded):
    """Squared norms of the ``total`` candidates, then far dummies up to ``padded``: no scalar
    tail in the sweeps."""
    for q in range(total):
        qq[q] = qx[q] * qx[q] + qy[q] * qy[q] + qz[q] * qz[q]
    for q in range(total, padded):
        qx[q] = np.float32(1e15)
        qy[q] = np.float32(1e15)
        qz[q] = np.float32(1e15)
        qq[q] = np.float32(3e30)

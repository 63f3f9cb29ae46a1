"""Measures of pieces and segments: boxes, moments, centroids and oriented boxes.

Seed growth cuts the cloud into pieces (one per component of a class), and
the later steps group pieces into segments. Pieces are measured once, in one
pass over the points; a segment's box and moments are then those of its
pieces, summed. Only the oriented box needs the points again.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from scipy import ndimage

from ..grid import bounds
from ..pointcloud import AREA_CODES

# columns of the summed moments: x, y, z, xx, xy, yy, count, then heap and rough counts when known
COUNT, HEAP, ROUGH = 6, 7, 8


@nb.njit(cache=True)
def _piece_moments(xyz, labels, m):
    """Per piece: box, coordinate sums (x, y, z), second moments (xx, xy, yy) and count, in one pass.

    Raw moments in float64 lose nothing that matters here: coordinates are local
    (hundreds of metres) and the smallest spread of interest is centimetres.
    """
    bmin = np.full((m, 3), np.inf)
    bmax = np.full((m, 3), -np.inf)
    s1 = np.zeros((m, 3))
    s2 = np.zeros((m, 3))
    cnt = np.zeros(m, dtype=np.int64)
    for i in range(xyz.shape[0]):
        s = labels[i]
        if s < 0:
            continue
        cnt[s] += 1
        for a in range(3):
            v = xyz[i, a]
            bmin[s, a] = min(bmin[s, a], v)
            bmax[s, a] = max(bmax[s, a], v)
            s1[s, a] += v
        s2[s, 0] += xyz[i, 0] * xyz[i, 0]
        s2[s, 1] += xyz[i, 0] * xyz[i, 1]
        s2[s, 2] += xyz[i, 1] * xyz[i, 1]
    return bmin, bmax, s1, s2, cnt


def _piece_sums(xyz, raw, m):
    """Boxes and summed moment columns (x, y, z, xx, xy, yy, count) of the ``m`` pieces of ``raw``."""
    bmin, bmax, s1, s2, cnt = _piece_moments(xyz, raw, m)
    return bmin, bmax, np.hstack([s1, s2, cnt[:, None]])


@nb.njit(cache=True)
def _group(seg, m, bmin0, bmax0, sums0):
    """Boxes and summed columns of the segments that pieces belong to (``seg``: piece -> segment)."""
    bmin = np.full((m, 3), np.inf)
    bmax = np.full((m, 3), -np.inf)
    sums = np.zeros((m, sums0.shape[1]))
    for i in range(seg.shape[0]):
        g = seg[i]
        for a in range(3):
            bmin[g, a] = min(bmin[g, a], bmin0[i, a])
            bmax[g, a] = max(bmax[g, a], bmax0[i, a])
        for a in range(sums0.shape[1]):
            sums[g, a] += sums0[i, a]
    return bmin, bmax, sums


def _regroup(seg, root, cls):
    """The piece map, classes and count after merging segments into their roots (numbered 0..m-1)."""
    _, dense = np.unique(root, return_inverse=True)
    merged_cls = np.zeros(int(dense.max()) + 1, dtype=np.uint8)
    merged_cls[dense] = cls
    return dense[seg], merged_cls, len(merged_cls)


@nb.njit(cache=True)
def _boxes(xyz, labels, bmin, bmax):
    for i in range(xyz.shape[0]):
        s = labels[i]
        if s < 0:
            continue
        for a in range(3):
            v = xyz[i, a]
            if v < bmin[s, a]:
                bmin[s, a] = v
            if v > bmax[s, a]:
                bmax[s, a] = v


@nb.njit(cache=True)
def _obb_extents(xyz, raw, seg, centroid, cos_yaw, sin_yaw, out_lo, out_hi):
    for i in range(xyz.shape[0]):
        if raw[i] < 0:
            continue
        s = seg[raw[i]]
        c = cos_yaw[s]
        si = sin_yaw[s]
        dx = xyz[i, 0] - centroid[s, 0]
        dy = xyz[i, 1] - centroid[s, 1]
        u = c * dx + si * dy
        v = -si * dx + c * dy
        out_lo[s, 0] = min(out_lo[s, 0], u)
        out_hi[s, 0] = max(out_hi[s, 0], u)
        out_lo[s, 1] = min(out_lo[s, 1], v)
        out_hi[s, 1] = max(out_hi[s, 1], v)


def _measure(xyz, raw, seg, m, bmin, bmax, sums):
    """Centroids, counts and oriented boxes of the segments from their pieces' summed moments
    (``sums`` columns: x, y, z, xx, xy, yy, count) and one pass over the points.

    The oriented box has the principal axes of the footprint (major, minor) and a vertical z.
    """
    cnt = sums[:, COUNT].astype(np.int64)
    w = np.maximum(cnt, 1)[:, None]
    cen = sums[:, :3] / w
    cxx = sums[:, 3] / w[:, 0] - cen[:, 0] ** 2
    cxy = sums[:, 4] / w[:, 0] - cen[:, 0] * cen[:, 1]
    cyy = sums[:, 5] / w[:, 0] - cen[:, 1] ** 2
    yaw = 0.5 * np.arctan2(2 * cxy, cxx - cyy)
    lo = np.full((m, 2), np.inf)
    hi = np.full((m, 2), -np.inf)
    c, s = np.cos(yaw), np.sin(yaw)
    _obb_extents(xyz, raw, seg, cen, c, s, lo, hi)
    mid = 0.5 * (lo + hi)
    obb_c = np.c_[cen[:, 0] + c * mid[:, 0] - s * mid[:, 1], cen[:, 1] + s * mid[:, 0] + c * mid[:, 1],
                  0.5 * (bmin[:, 2] + bmax[:, 2])]
    obb_h = np.c_[0.5 * (hi - lo), 0.5 * (bmax[:, 2] - bmin[:, 2])]
    return cen, cnt, obb_c, obb_h, yaw


@nb.njit(cache=True)
def _column_floor(xyz, ground, lo, cell, nx, ny):
    floor = np.full((nx, ny), np.inf)
    for i in range(xyz.shape[0]):
        if ground[i]:
            a = int((xyz[i, 0] - lo[0]) / cell)
            b = int((xyz[i, 1] - lo[1]) / cell)
            floor[a, b] = min(floor[a, b], xyz[i, 2])
    return floor


@nb.njit(cache=True, parallel=True)
def _above(xyz, floor, lo, cell, clearance, out):
    for i in nb.prange(xyz.shape[0]):
        a = int((xyz[i, 0] - lo[0]) / cell)
        b = int((xyz[i, 1] - lo[1]) / cell)
        out[i] = xyz[i, 2] > floor[a, b] + clearance


def _lifted(xyz, codes, p):
    """Points more than ``ground_clearance`` above the lowest ground point of their
    ``ground_cell`` column (columns without ground take the nearest column's)."""
    ground = codes == AREA_CODES["ground"]
    if not ground.any():
        return np.ones(len(xyz), dtype=bool)
    lo, hi = bounds(xyz)
    nx, ny = (int((hi[k] - lo[k]) / p.ground_cell) + 1 for k in range(2))
    floor = _column_floor(xyz, ground, lo, float(p.ground_cell), nx, ny)
    empty = ~np.isfinite(floor)
    if empty.any():
        _, (ni, nj) = ndimage.distance_transform_edt(empty, return_indices=True)
        floor = floor[ni, nj]
    out = np.empty(len(xyz), dtype=bool)
    _above(xyz, floor, lo, float(p.ground_cell), float(p.ground_clearance), out)
    return out


def _piece_stats(xyz, raw, codes, nxt, heap, rough, p):
    """Per piece: box; the box of the points that reach out to other pieces (building points at
    ground level, a floor or ground taken for building, would glue neighbours together through
    the ground); and summed columns x, y, z, xx, xy, yy, count, then heap and rough counts when
    given."""
    has = raw >= 0
    bmin0, bmax0, s1, s2, cnt0 = _piece_moments(xyz, raw, nxt)
    reach = np.where(_lifted(xyz, codes, p) | (codes != AREA_CODES["building"]), raw, -1)
    rmin0 = np.full((nxt, 3), np.inf)
    rmax0 = np.full((nxt, 3), -np.inf)
    _boxes(xyz, reach, rmin0, rmax0)
    cols = [s1, s2, cnt0[:, None]]
    for mask in (heap, rough if heap is not None else None):
        if mask is not None:
            weights = np.asarray(mask, bool)[has].astype(float)
            cols.append(np.bincount(raw[has], weights=weights, minlength=nxt)[:, None])
    return bmin0, bmax0, rmin0, rmax0, np.hstack(cols)

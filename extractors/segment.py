"""Segmentation by seed growth: a point joins an object when it lies within F of one of its points and has its class.

The paper's rule, made exact and fast with a 3D grid. Points are binned in
voxels of edge F / sqrt(3), so all points of one voxel lie within F of each
other and belong to one object. Two voxels are joined when some pair of their
points is closer than F; only voxels up to two apart can hold such a pair, and
they are visited by a sweep over the sorted voxel keys with one pointer per
neighbouring grid row, so there is no hash lookup. The components of that
graph (union-find) are the objects: the same result as growing each object
point by point from a seed, without the per-point neighbour search.

Each object gets its class, point count, centroid, axis-aligned box and an
oriented box (principal axes of the footprint, vertical z).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numba as nb
import numpy as np

from .pointcloud import AREA_CODES


@dataclass(frozen=True)
class SegmentParams:
    """Parameters of :func:`segment`.

    Attributes
    ----------
    distance : float
        F: a point within this distance (m) of an object's point, with the same class, joins it.
    min_points : int
        Segments with fewer points are left out of the model (their points keep their class).
    merge_gap : float or None
        Segments of one class whose boxes come within this distance (m) are
        merged: far from the scanner a wall breaks into pieces farther apart
        than F (None: no merging, the paper's rule alone).
    building_min_height, building_min_footprint : float
        A building segment lower than this (m) and with a smaller oriented
        footprint (m2) is a car, a container or a loose slab: it becomes "other".
        The grid classes see only planes, and a car is made of planes.
    """

    distance: float = 0.2
    min_points: int = 30
    merge_gap: float | None = 0.5
    building_min_height: float = 2.5
    building_min_footprint: float = 15.0

    def __post_init__(self):
        if not self.distance > 0:
            raise ValueError(f"segment distance F must be positive, got {self.distance}")
        if self.min_points < 1:
            raise ValueError("min_points must be at least 1")

    def to_dict(self) -> dict:
        return asdict(self)


# forward neighbour rows (dx, dy) of a voxel in lexicographic (x, y, z) key order, with their dz range
_ROWS = np.array([(0, 0, 1)] + [(0, dy, -2) for dy in (1, 2)] + [(dx, dy, -2) for dx in (1, 2) for dy in range(-2, 3)],
                 dtype=np.int64)


@nb.njit(cache=True, inline="always")
def _find(parent, a):
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@nb.njit(cache=True)
def _link_voxels(mode, vkeys, dims, begin, end, pts, link2, cv, nv, cos_max, step, parent):
    """Union the voxels that are linked; ``mode`` 0: a point pair within sqrt(link2);
    mode 1: smooth surface (centroids within sqrt(link2), mean normals within acos(cos_max),
    centroid off the other's tangent plane by at most ``step``).

    ``vkeys`` are the sorted keys (x * NY + y) * NZ + z of the occupied voxels (coordinates >= 2).
    """
    nvox = vkeys.shape[0]
    nrow = _ROWS.shape[0]
    ptr = np.zeros(nrow, dtype=np.int64)
    ny = dims[1]
    nz = dims[2]
    for a in range(nvox):
        ka = vkeys[a]
        for r in range(nrow):
            dx = _ROWS[r, 0]
            dy = _ROWS[r, 1]
            dz0 = _ROWS[r, 2]
            base = ka + (dx * ny + dy) * nz
            lo = base + dz0
            hi = base + 2
            p = ptr[r]
            while p < nvox and vkeys[p] < lo:
                p += 1
            ptr[r] = p
            while p < nvox and vkeys[p] <= hi:
                b = p
                p += 1
                dz = vkeys[b] - base
                if mode == 0:
                    # nearest possible distance between the two voxels' points
                    gx = max(abs(dx) - 1, 0)
                    gy = max(abs(dy) - 1, 0)
                    gz = max(abs(dz) - 1, 0)
                    if gx + gy + gz > 0 and (gx * gx + gy * gy + gz * gz) * cv[0, 0] >= link2:
                        continue
                ra = _find(parent, a)
                rb = _find(parent, b)
                if ra == rb:
                    continue
                linked = False
                if mode == 0:
                    for i in range(begin[a], end[a]):
                        for j in range(begin[b], end[b]):
                            ex = pts[i, 0] - pts[j, 0]
                            ey = pts[i, 1] - pts[j, 1]
                            ez = pts[i, 2] - pts[j, 2]
                            if ex * ex + ey * ey + ez * ez < link2:
                                linked = True
                                break
                        if linked:
                            break
                else:
                    ex = cv[b, 0] - cv[a, 0]
                    ey = cv[b, 1] - cv[a, 1]
                    ez = cv[b, 2] - cv[a, 2]
                    if ex * ex + ey * ey + ez * ez < link2:
                        c = nv[a, 0] * nv[b, 0] + nv[a, 1] * nv[b, 1] + nv[a, 2] * nv[b, 2]
                        if c >= cos_max:
                            da = abs(ex * nv[a, 0] + ey * nv[a, 1] + ez * nv[a, 2])
                            db = abs(ex * nv[b, 0] + ey * nv[b, 1] + ez * nv[b, 2])
                            linked = da <= step and db <= step
                if linked:
                    if ra < rb:
                        parent[rb] = ra
                    else:
                        parent[ra] = rb


@nb.njit(cache=True)
def _roots(parent):
    for a in range(parent.shape[0]):
        parent[a] = _find(parent, a)
    return parent


def voxelise(xyz: np.ndarray, voxel: float):
    """Sort points into voxels: (order, sorted voxel keys, begin, end, dims).

    Keys are (x * NY + y) * NZ + z of voxel coordinates shifted by 2, so that
    the neighbours two voxels away never wrap.
    """
    lo = xyz.min(axis=0)
    iv = np.floor((xyz - lo) / voxel).astype(np.int64) + 2
    dims = iv.max(axis=0) + 3
    if float(dims[0]) * float(dims[1]) * float(dims[2]) >= 2.0 ** 62:
        raise ValueError(f"cloud extent too large for voxels of {voxel} m")
    key = (iv[:, 0] * dims[1] + iv[:, 1]) * dims[2] + iv[:, 2]
    order = np.argsort(key, kind="stable")
    sk = key[order]
    starts = np.flatnonzero(np.r_[True, sk[1:] != sk[:-1]])
    begin = starts
    end = np.r_[starts[1:], len(sk)]
    return order, sk[starts], begin, end, dims


def point_components(xyz: np.ndarray, distance: float) -> np.ndarray:
    """Label of the connected component of each point, where points closer than ``distance`` connect.

    Labels are 0..m-1, numbered by first appearance in input order.
    """
    xyz = np.ascontiguousarray(xyz, dtype=np.float64)
    n = len(xyz)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    voxel = distance / math.sqrt(3.0) * (1.0 - 1e-9)
    order, vkeys, begin, end, dims = voxelise(xyz, voxel)
    pts = xyz[order]
    parent = np.arange(len(vkeys), dtype=np.int64)
    cv = np.full((1, 3), voxel * voxel)   # mode 0 reads the squared voxel edge from cv[0, 0]
    _link_voxels(0, vkeys, dims, begin, end, pts, distance * distance, cv, np.zeros((1, 3)), 0.0, 0.0, parent)
    root = _roots(parent)
    per_sorted = np.repeat(root, end - begin)
    labels = np.empty(n, dtype=np.int64)
    labels[order] = per_sorted
    _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first)] = np.arange(len(first))
    return rank[inverse]


@nb.njit(cache=True)
def _object_stats(xyz, labels, m, out_min, out_max, out_sum, out_cov, out_count):
    for i in range(xyz.shape[0]):
        s = labels[i]
        if s < 0:
            continue
        out_count[s] += 1
        for a in range(3):
            v = xyz[i, a]
            out_min[s, a] = min(out_min[s, a], v)
            out_max[s, a] = max(out_max[s, a], v)
            out_sum[s, a] += v
    for s in range(m):
        if out_count[s] > 0:
            for a in range(3):
                out_sum[s, a] /= out_count[s]
    for i in range(xyz.shape[0]):
        s = labels[i]
        if s < 0:
            continue
        dx = xyz[i, 0] - out_sum[s, 0]
        dy = xyz[i, 1] - out_sum[s, 1]
        out_cov[s, 0] += dx * dx
        out_cov[s, 1] += dx * dy
        out_cov[s, 2] += dy * dy


@nb.njit(cache=True)
def _merge_boxes(order, bmin, bmax, cls, gap, parent):
    """Union the boxes of one class that come within ``gap``, by a sweep along x."""
    m = order.shape[0]
    for t in range(m):
        a = order[t]
        for u in range(t + 1, m):
            b = order[u]
            if bmin[b, 0] > bmax[a, 0] + gap:
                break
            if cls[a] != cls[b]:
                continue
            if (bmin[b, 1] <= bmax[a, 1] + gap and bmin[a, 1] <= bmax[b, 1] + gap
                    and bmin[b, 2] <= bmax[a, 2] + gap and bmin[a, 2] <= bmax[b, 2] + gap):
                ra = _find(parent, a)
                rb = _find(parent, b)
                if ra != rb:
                    parent[max(ra, rb)] = min(ra, rb)


def _merge_fragments(xyz, raw, m, codes, gap):
    bmin = np.full((m, 3), np.inf)
    bmax = np.full((m, 3), -np.inf)
    cen = np.zeros((m, 3))
    cov = np.zeros((m, 3))
    cnt = np.zeros(m, dtype=np.int64)
    _object_stats(xyz, raw, m, bmin, bmax, cen, cov, cnt)
    cls = np.zeros(m, dtype=np.int64)
    has = raw >= 0
    cls[raw[has]] = codes[has]
    parent = np.arange(m, dtype=np.int64)
    _merge_boxes(np.argsort(bmin[:, 0], kind="stable"), bmin, bmax, cls, float(gap), parent)
    root = _roots(parent)
    _, dense = np.unique(root, return_inverse=True)
    return np.where(has, dense[np.maximum(raw, 0)], -1)


@nb.njit(cache=True)
def _obb_extents(xyz, labels, centroid, yaw, out_lo, out_hi):
    for i in range(xyz.shape[0]):
        s = labels[i]
        if s < 0:
            continue
        c = math.cos(yaw[s])
        si = math.sin(yaw[s])
        dx = xyz[i, 0] - centroid[s, 0]
        dy = xyz[i, 1] - centroid[s, 1]
        u = c * dx + si * dy
        v = -si * dx + c * dy
        out_lo[s, 0] = min(out_lo[s, 0], u)
        out_hi[s, 0] = max(out_hi[s, 0], u)
        out_lo[s, 1] = min(out_lo[s, 1], v)
        out_hi[s, 1] = max(out_hi[s, 1], v)


@dataclass
class Segments:
    """Segmentation result: per-point object ids and per-object arrays (local metres)."""

    labels: np.ndarray       # (n,) int64 object id, -1 for points in segments below min_points
    area_class: np.ndarray   # (m,) ASPRS code per object
    count: np.ndarray        # (m,)
    bbox_min: np.ndarray     # (m, 3)
    bbox_max: np.ndarray     # (m, 3)
    centroid: np.ndarray     # (m, 3)
    obb_centre: np.ndarray   # (m, 3)
    obb_half: np.ndarray     # (m, 3) half extents along (major, minor, z)
    obb_yaw: np.ndarray      # (m,) radians

    def __len__(self) -> int:
        return len(self.count)


def segment(xyz: np.ndarray, codes: np.ndarray, params: SegmentParams | None = None) -> Segments:
    """Seed-growth segmentation of a classified cloud (ASPRS ``codes`` per point).

    Examples
    --------
    >>> import numpy as np
    >>> a = np.c_[np.linspace(0, 1, 50), np.zeros(50), np.zeros(50)]
    >>> s = segment(np.vstack([a, a + [3, 0, 0]]), np.full(100, 6), SegmentParams(min_points=10))
    >>> len(s), s.count.tolist()
    (2, [50, 50])
    """
    p = params or SegmentParams()
    xyz = np.ascontiguousarray(xyz, dtype=np.float64)
    codes = np.asarray(codes)
    n = len(xyz)
    raw = np.full(n, -1, dtype=np.int64)
    nxt = 0
    for code in sorted(AREA_CODES.values()):
        idx = np.flatnonzero(codes == code)
        if len(idx) == 0:
            continue
        lab = point_components(xyz[idx], p.distance)
        raw[idx] = lab + nxt
        nxt += int(lab.max()) + 1
    if p.merge_gap is not None and nxt > 1:
        raw = _merge_fragments(xyz, raw, nxt, codes, p.merge_gap)
        nxt = int(raw.max()) + 1
    counts = np.bincount(raw[raw >= 0], minlength=nxt)
    keep = counts >= p.min_points
    new_id = np.full(nxt, -1, dtype=np.int64)
    new_id[keep] = np.arange(int(keep.sum()))
    labels = np.where(raw >= 0, new_id[np.maximum(raw, 0)], -1)
    m = int(keep.sum())
    cls = np.zeros(m, dtype=np.uint8)
    has = labels >= 0
    cls[labels[has]] = codes[has]
    bmin = np.full((m, 3), np.inf)
    bmax = np.full((m, 3), -np.inf)
    cen = np.zeros((m, 3))
    cov = np.zeros((m, 3))
    cnt = np.zeros(m, dtype=np.int64)
    _object_stats(xyz, labels, m, bmin, bmax, cen, cov, cnt)
    yaw = 0.5 * np.arctan2(2 * cov[:, 1], cov[:, 0] - cov[:, 2])
    lo = np.full((m, 2), np.inf)
    hi = np.full((m, 2), -np.inf)
    _obb_extents(xyz, labels, cen, yaw, lo, hi)
    mid = 0.5 * (lo + hi)
    c, s = np.cos(yaw), np.sin(yaw)
    obb_c = np.c_[cen[:, 0] + c * mid[:, 0] - s * mid[:, 1], cen[:, 1] + s * mid[:, 0] + c * mid[:, 1],
                  0.5 * (bmin[:, 2] + bmax[:, 2])]
    obb_h = np.c_[0.5 * (hi - lo), 0.5 * (bmax[:, 2] - bmin[:, 2])]
    return Segments(labels, cls, cnt, bmin, bmax, cen, obb_c, obb_h, yaw)


def demote_small_buildings(seg: Segments, codes: np.ndarray, params: SegmentParams | None = None) -> np.ndarray:
    """Turn building segments too small to be a building into "other"; returns the new per-point codes.

    ``seg.area_class`` is updated in place.
    """
    p = params or SegmentParams()
    height = seg.bbox_max[:, 2] - seg.bbox_min[:, 2]
    footprint = 4.0 * seg.obb_half[:, 0] * seg.obb_half[:, 1]
    small = (seg.area_class == AREA_CODES["building"]) & (height < p.building_min_height) & \
            (footprint < p.building_min_footprint)
    seg.area_class[small] = AREA_CODES["other"]
    out = np.array(codes, copy=True)
    hit = seg.labels >= 0
    hit[hit] = small[seg.labels[hit]]
    out[hit] = AREA_CODES["other"]
    return out

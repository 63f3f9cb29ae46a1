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
from dataclasses import dataclass

import numba as nb
import numpy as np
from scipy import ndimage

from .grid import bounds, gather_rows, sort_keys, sorted_runs
from .params import SegmentParams
from .pointcloud import AREA_CODES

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
def _link_voxels(mode, vkeys, dims, begin, end, pts, link2, cv, nv, cos_max, step, parent, reach=2):
    """Union the voxels that are linked; ``mode`` 0: a point pair within sqrt(link2);
    mode 1: smooth surface (centroids within sqrt(link2), mean normals within acos(cos_max),
    centroid off the other's tangent plane by at most ``step``).

    ``vkeys`` are the sorted keys (x * NY + y) * NZ + z of the occupied voxels (coordinates >= 2).
    Only voxels up to ``reach`` (1 or 2) apart on each axis are visited.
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
            if abs(dx) > reach or abs(dy) > reach:
                continue
            dz0 = _ROWS[r, 2] if _ROWS[r, 2] > 0 else -reach
            base = ka + (dx * ny + dy) * nz
            lo = base + dz0
            hi = base + reach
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
def _union(parent, a, b):
    ra = _find(parent, a)
    rb = _find(parent, b)
    if ra != rb:
        parent[max(ra, rb)] = min(ra, rb)


@nb.njit(cache=True)
def _roots(parent):
    for a in range(parent.shape[0]):
        parent[a] = _find(parent, a)
    return parent


@nb.njit(cache=True, parallel=True)
def _voxel_keys(xyz, lo, voxel, dims, out):
    inv = 1.0 / voxel
    for i in nb.prange(xyz.shape[0]):
        ix = np.int64((xyz[i, 0] - lo[0]) * inv) + 2
        iy = np.int64((xyz[i, 1] - lo[1]) * inv) + 2
        iz = np.int64((xyz[i, 2] - lo[2]) * inv) + 2
        out[i] = (ix * dims[1] + iy) * dims[2] + iz


def voxelise(xyz: np.ndarray, voxel: float):
    """Sort points into voxels: (order, sorted voxel keys, begin, end, dims).

    Keys are (x * NY + y) * NZ + z of voxel coordinates shifted by 2, so that
    the neighbours two voxels away never wrap.
    """
    xyz = np.ascontiguousarray(xyz, dtype=np.float64)
    lo, hi = bounds(xyz)
    dims = np.floor((hi - lo) / voxel).astype(np.int64) + 5
    if float(dims[0]) * float(dims[1]) * float(dims[2]) >= 2.0 ** 62:
        raise ValueError(f"cloud extent too large for voxels of {voxel} m")
    keys = np.empty(len(xyz), dtype=np.int64)
    _voxel_keys(xyz, lo, float(voxel), dims, keys)
    order, sorted_keys = sort_keys(keys)   # ties in input order
    vkeys, starts = sorted_runs(sorted_keys, 0)
    return order, vkeys, starts[:-1], starts[1:], dims


@nb.njit(cache=True)
def _first_appearance(labels):
    """Renumber labels 0..m-1 in order of first appearance."""
    mx = labels.max() + 1
    new = np.full(mx, -1, dtype=np.int64)
    out = np.empty_like(labels)
    m = 0
    for i in range(labels.shape[0]):
        lab = labels[i]
        if new[lab] < 0:
            new[lab] = m
            m += 1
        out[i] = new[lab]
    return out


@nb.njit(cache=True, parallel=True)
def _scatter_roots(order, begin, end, root, out):
    for v in nb.prange(begin.shape[0]):
        for t in range(begin[v], end[v]):
            out[order[t]] = root[v]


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
    pts = gather_rows(xyz, order)
    parent = np.arange(len(vkeys), dtype=np.int64)
    cv = np.full((1, 3), voxel * voxel)   # mode 0 reads the squared voxel edge from cv[0, 0]
    # touching voxels first: they join most of an object, so the costlier pairs two voxels
    # apart are then mostly in one component already and skipped
    for reach in (1, 2):
        _link_voxels(0, vkeys, dims, begin, end, pts, distance * distance, cv, np.zeros((1, 3)), 0.0, 0.0, parent,
                     reach)
    root = _roots(parent)
    labels = np.empty(n, dtype=np.int64)
    _scatter_roots(order, begin, end, root, labels)
    return _first_appearance(labels)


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


@nb.njit(cache=True)
def _merge_boxes(order, bmin, bmax, cls, gap, gap_z, parent):
    """Union the boxes of one class within ``gap`` across and ``gap_z`` vertically (sweep along x)."""
    m = order.shape[0]
    for t in range(m):
        a = order[t]
        for u in range(t + 1, m):
            b = order[u]
            if bmin[b, 0] > bmax[a, 0] + gap:
                break
            if (cls[a] == cls[b] and bmin[b, 1] <= bmax[a, 1] + gap and bmin[a, 1] <= bmax[b, 1] + gap
                    and bmin[b, 2] <= bmax[a, 2] + gap_z and bmin[a, 2] <= bmax[b, 2] + gap_z):
                _union(parent, a, b)


@nb.njit(cache=True)
def _attach_fragments(big, small, bmin, bmax, cls, reach, root):
    """Each segment flagged ``small`` joins the nearest segment of ``big`` (sorted by box start
    along x) of its class whose box comes within ``reach`` on every axis."""
    for a in range(small.shape[0]):
        if not small[a]:
            continue
        best = reach
        pick = -1
        for u in range(big.shape[0]):
            b = big[u]
            if bmin[b, 0] > bmax[a, 0] + reach:
                break
            if cls[b] != cls[a]:
                continue
            g = 0.0
            for k in range(3):
                g = max(g, bmin[b, k] - bmax[a, k], bmin[a, k] - bmax[b, k])
            if g <= best:
                best = g
                pick = b
        if pick >= 0:
            root[a] = pick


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
    codes: np.ndarray        # (n,) ASPRS code per point after the shape check

    def __len__(self) -> int:
        return len(self.count)


def _measure(xyz, raw, seg, m, bmin, bmax, sums):
    """Centroids, counts and oriented boxes of the segments from their pieces' summed moments
    (``sums`` columns: x, y, z, xx, xy, yy, count) and one pass over the points."""
    cnt = sums[:, 6].astype(np.int64)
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


def _blocks(cls, bmin, bmax, obb_h, p):
    """Building segments that are cars, containers or loose blocks: low, small and thicker than a wall.

    The grid classes see planes, and a car is made of planes.
    """
    height = bmax[:, 2] - bmin[:, 2]
    width, thickness = 2 * obb_h[:, 0], 2 * obb_h[:, 1]
    return (cls == AREA_CODES["building"]) & (height < p.building_min_height) & \
        (width * thickness < p.building_min_footprint) & (thickness >= p.slab_max_thickness)


def _lines(cls, obb_h, p):
    """Building segments that are cables or wires: thin across and low for their length."""
    return ((cls == AREA_CODES["building"]) & (2 * obb_h[:, 1] < p.slab_max_thickness) & (2 * obb_h[:, 0] >= 2.0)
            & (obb_h[:, 2] < WALL_MIN_ASPECT * obb_h[:, 0]))


# A pole or a trunk seen from one side shows half its section: depth / width about 0.5.
PILLAR_ROUNDNESS = 0.25


def _pillars(cls, bmin, bmax, obb_h, p):
    """New classes for building segments narrower than ``pillar_max_width``: trunks under a crown, else poles."""
    out = cls.copy()
    # round in section: a wall piece seen through a gap is as narrow, but flat
    pillar = ((cls == AREA_CODES["building"]) & (2 * obb_h[:, 0] < p.pillar_max_width)
              & (obb_h[:, 1] >= PILLAR_ROUNDNESS * obb_h[:, 0]))
    out[pillar] = AREA_CODES["other"]
    veg = np.flatnonzero(cls == AREA_CODES["vegetation"])
    pil = np.flatnonzero(pillar)
    if len(veg) and len(pil):
        g = p.merge_gap or 0.0
        touch = ((bmin[pil][:, None] <= bmax[veg][None] + g) & (bmin[veg][None] <= bmax[pil][:, None] + g)).all(axis=2)
        out[pil[touch.any(axis=1)]] = AREA_CODES["vegetation"]
    return out


# Two wall pieces are on one line when their directions differ by less than this (degrees)
# and the centre of each is within this distance (m) of the other's line.
WALL_LINE_TURN_DEG = 5.0
WALL_LINE_OFFSET = 0.3
# A wall piece is at least this tall for its length (a far piece between windows is about 0.2;
# a cable 8 m long sags 0.25 m, 0.03).
WALL_MIN_ASPECT = 0.1
# A wall piece is at least this long (m).
WALL_MIN_LENGTH = 1.0
# Two pieces of one wall line join across a hidden gap of up to this many times wall_gap.
WALL_HIDDEN_GAP = 3.0
# A line is a piece's outer face when at most this share of its points lies on the far side.
WALL_FACE_STRAY = 0.05


def _gap_hidden(a, b, lo_end, hi_end, cls, bmin, bmax, obb_c, yaw, count, origins, p, samples=5, margin=0.5):
    """Whether every point of the gap [lo_end, hi_end] (along wall piece ``a``'s line, from its
    centre) between ``a`` and piece ``b`` is hidden from every scanner by the box of some other
    object: then the scanner could not have seen a wall there, and the gap is no evidence of
    two buildings."""
    c, sn = math.cos(yaw[a]), math.sin(yaw[a])
    z = 0.5 * (max(bmin[a, 2], bmin[b, 2]) + min(bmax[a, 2], bmax[b, 2]))
    t = lo_end + (hi_end - lo_end) * (np.arange(samples) + 0.5) / samples
    q = np.c_[obb_c[a, 0] + t * c, obb_c[a, 1] + t * sn, np.full(samples, z)]
    occ = np.flatnonzero((cls != AREA_CODES["ground"]) & (count >= p.min_points))
    occ = occ[(occ != a) & (occ != b)]
    if len(occ) == 0:
        return False
    lo, hi = bmin[occ], bmax[occ]
    for o in np.asarray(origins, dtype=float).reshape(-1, 3):
        d = q - o                                   # (samples, 3)
        length = np.linalg.norm(d, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / d
            t0 = (lo[None] - o) * inv[:, None]      # (samples, boxes, 3)
            t1 = (hi[None] - o) * inv[:, None]
        t0 = np.where(np.isnan(t0), -np.inf, t0)
        t1 = np.where(np.isnan(t1), np.inf, t1)
        enter = np.minimum(t0, t1).max(axis=2)
        leave = np.maximum(t0, t1).min(axis=2)
        hit = (enter <= leave) & (leave >= 0) & (enter <= (1 - margin / np.maximum(length, margin))[:, None])
        if not hit.any(axis=1).all():
            return False
    return True


# A pole or a trunk standing in rubble: 0.5 m columns of a heap segment that rise at least
# 2 m above its usual top (the 90th percentile of the column tops), in a group of at most four
# columns; their points (and those of the columns around) above that top + 0.3 m are split off.
SPIKE_CELL = 0.5
SPIKE_RISE = 2.0
SPIKE_MAX_COLUMNS = 4


def _standing_in_rubble(xyz, raw, seg, cls, heaped, count, p):
    """Points of poles and trunks that seed growth joined to the rubble they stand in, as a list of
    index arrays (one per pole); a heap segment is mostly made of points in heap cells."""
    cand = np.flatnonzero((cls == AREA_CODES["building"]) & (heaped > p.heap_fraction * np.maximum(count, 1))
                          & (count >= 10 * p.min_points))
    if len(cand) == 0:
        return []
    # the points of the candidate pieces only (a mask per piece; the extra last entry takes raw = -1)
    idx = np.flatnonzero(np.r_[np.isin(seg, cand), False][raw])
    point_seg = seg[raw[idx]]
    order = np.argsort(point_seg, kind="stable")
    idx, point_seg = idx[order], point_seg[order]
    bounds_ = np.searchsorted(point_seg, cand)
    out = []
    for a, b in zip(bounds_, np.r_[bounds_[1:], len(idx)], strict=True):
        m = idx[a:b]
        q = xyz[m]
        ij = np.floor((q[:, :2] - q[:, :2].min(axis=0)) / SPIKE_CELL).astype(np.int64)
        top = np.full(tuple(ij.max(axis=0) + 1), -np.inf)
        np.maximum.at(top, (ij[:, 0], ij[:, 1]), q[:, 2])
        occupied = np.isfinite(top)
        usual = np.percentile(top[occupied], 90)
        spike = occupied & (top > usual + SPIKE_RISE)
        if not spike.any():
            continue
        region, k = ndimage.label(spike, np.ones((3, 3)))
        for r in range(1, k + 1):
            cells = region == r
            if cells.sum() > SPIKE_MAX_COLUMNS:
                continue
            # with the columns around: a pole on a cell edge spreads over both
            cells = ndimage.binary_dilation(cells, np.ones((3, 3)))
            sel = cells[ij[:, 0], ij[:, 1]] & (q[:, 2] > usual + 0.3)
            if sel.sum() >= p.min_points:
                out.append(m[sel])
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


def _split_off(xyz, raw, seg, cls, nxt, m, parts):
    """Each index array of ``parts`` becomes a piece and a building segment of its own; returns the
    new piece labels, piece map, classes, segment count and the segments' boxes and sums."""
    raw = raw.copy()
    for k, pts in enumerate(parts):
        raw[pts] = nxt + k
    seg = np.r_[seg, m + np.arange(len(parts))]
    cls = np.r_[cls, np.full(len(parts), AREA_CODES["building"], np.uint8)]
    bmin0, bmax0, s1, s2, cnt0 = _piece_moments(xyz, raw, nxt + len(parts))
    bmin, bmax, sums = _group(seg, m + len(parts), bmin0, bmax0, np.hstack([s1, s2, cnt0[:, None]]))
    return raw, seg, cls, m + len(parts), bmin, bmax, sums


def _hidden_on_line(s, o, cls, bmin, bmax, obb_c, obb_h, yaw, count, origins, p, gz, points_of):
    """Pairs (wall piece in ``s``, other building piece in ``o``) where the wall's line is an
    outer face of the other (at least ``min_points`` of its points on the line beyond the wall's
    end, over at least a wall's length, and nearly all the rest on one side), across a gap that
    no scanner could see: the far part of a building seen through two openings is often one wall
    piece and an L of two walls. ``points_of(k)`` gives the points of piece ``k``."""
    pairs = []
    s = s[count[s] >= p.min_points]
    # pieces whose points all lie near the ground have no raised box
    o = o[(count[o] >= p.min_points) & np.isfinite(bmin[o]).all(axis=1)
          & np.isfinite(bmax[o]).all(axis=1)]
    if len(s) == 0 or len(o) == 0:
        return pairs
    # cheap test first: the corners of the others' boxes, in each wall's frame
    cx = np.stack([bmin[o, 0], bmin[o, 0], bmax[o, 0], bmax[o, 0]], axis=1)   # (others, 4)
    cy = np.stack([bmin[o, 1], bmax[o, 1], bmin[o, 1], bmax[o, 1]], axis=1)
    c, sn = np.cos(yaw[s])[:, None, None], np.sin(yaw[s])[:, None, None]
    dx = cx[None] - obb_c[s, 0][:, None, None]
    dy = cy[None] - obb_c[s, 1][:, None, None]
    t = c * dx + sn * dy                                                     # (walls, others, 4)
    off = -sn * dx + c * dy
    h = obb_h[s, 0][:, None]
    tmin, tmax = t.min(axis=2), t.max(axis=2)
    gap = np.where(tmin > h, tmin - h, np.where(tmax < -h, -h - tmax, 0.0))
    zmeet = (bmin[o][None, :, 2] <= bmax[s][:, None, 2] + gz) & (bmin[s][:, None, 2] <= bmax[o][None, :, 2] + gz)
    cand = ((off.min(axis=2) <= WALL_LINE_OFFSET) & (off.max(axis=2) >= -WALL_LINE_OFFSET) & zmeet
            & (gap <= WALL_HIDDEN_GAP * p.wall_gap) & (np.maximum(tmin - h, -h - tmax) > p.wall_gap))
    for i, j in zip(*np.nonzero(cand), strict=True):
        a, k = s[i], o[j]
        q = points_of(k)
        ca, sa = math.cos(yaw[a]), math.sin(yaw[a])
        qt = (q[:, 0] - obb_c[a, 0]) * ca + (q[:, 1] - obb_c[a, 1]) * sa
        qo = -(q[:, 0] - obb_c[a, 0]) * sa + (q[:, 1] - obb_c[a, 1]) * ca
        on = (np.abs(qo) < WALL_LINE_OFFSET) & (np.abs(qt) > h[i, 0])
        ahead = on & (qt > 0)
        side = ahead if ahead.sum() >= (on & (qt < 0)).sum() else on & (qt < 0)
        # a stretch of wall along the line, not a wall across it, and an outer face: the line
        # does not cross the other piece (its roof, its inner walls)
        if side.sum() < p.min_points or np.ptp(qt[side]) < WALL_MIN_LENGTH:
            continue
        if min((qo > WALL_LINE_OFFSET).mean(), (qo < -WALL_LINE_OFFSET).mean()) > WALL_FACE_STRAY:
            continue
        near = qt[side].min() if side is ahead else qt[side].max()
        g = abs(near) - h[i, 0]
        if not p.wall_gap < g <= WALL_HIDDEN_GAP * p.wall_gap:
            continue
        ends = (h[i, 0], near) if near > 0 else (near, -h[i, 0])
        if _gap_hidden(a, k, *ends, cls, bmin, bmax, obb_c, yaw, count, origins, p):
            pairs.append((a, k))
    return pairs


def _join_walls(cls, bmin, bmax, obb_c, obb_h, yaw, p, count=None, origins=None, points_of=None):
    """Roots after joining building pieces along walls: a wall piece (a thin slab) reaches
    ``wall_gap`` further along its length (across a door or a window) and 0.5 m across it.

    Returns None when nothing joins.
    """
    # a wall piece is a thin slab, not a line: a cable hung between two buildings is as thin, but
    # low for its length, and must not join them
    slab = ((cls == AREA_CODES["building"]) & (2 * obb_h[:, 1] < p.slab_max_thickness)
            & (2 * obb_h[:, 0] >= WALL_MIN_LENGTH) & (obb_h[:, 2] >= WALL_MIN_ASPECT * obb_h[:, 0]))
    if not slab.any():
        return None
    lo, hi = bmin.copy(), bmax.copy()
    s = np.flatnonzero(slab)
    c, sn = np.cos(yaw[s]), np.sin(yaw[s])
    along = obb_h[s, 0] + p.wall_gap
    across = obb_h[s, 1] + 0.5
    # the axis-aligned box of the lengthened slab
    ex = np.abs(c) * along + np.abs(sn) * across
    ey = np.abs(sn) * along + np.abs(c) * across
    lo[s, 0], hi[s, 0] = obb_c[s, 0] - ex, obb_c[s, 0] + ex
    lo[s, 1], hi[s, 1] = obb_c[s, 1] - ey, obb_c[s, 1] + ey
    # a lengthened piece must meet another piece as it is (two lengthened walls would bridge twice the gap)
    b = np.flatnonzero(cls == AREA_CODES["building"])
    gz = max(p.merge_gap or 0.0, p.merge_gap_z)
    meet = ((lo[b][:, None, :2] <= bmax[b][None, :, :2]) & (bmin[b][None, :, :2] <= hi[b][:, None, :2])).all(axis=2)
    meet &= (bmin[b][None, :, 2] <= bmax[b][:, None, 2] + gz) & (bmin[b][:, None, 2] <= bmax[b][None, :, 2] + gz)
    # two pieces of one straight wall, far from the scanner, are broken by whatever stands in
    # front of it: on one line, both reach across the gap, if no scanner could have seen the gap
    ys, cs_ = yaw[s], obb_c[s]
    turn = np.abs(((ys[:, None] - ys[None]) + np.pi / 2) % np.pi - np.pi / 2)
    d = cs_[None, :, :2] - cs_[:, None, :2]
    off = np.abs(-np.sin(ys)[:, None] * d[..., 0] + np.cos(ys)[:, None] * d[..., 1])
    along = np.cos(ys)[:, None] * d[..., 0] + np.sin(ys)[:, None] * d[..., 1]
    gap = np.abs(along) - obb_h[s, 0][:, None] - obb_h[s, 0][None]
    zmeet = (bmin[s][None, :, 2] <= bmax[s][:, None, 2] + gz) & (bmin[s][:, None, 2] <= bmax[s][None, :, 2] + gz)
    line = ((turn < np.radians(WALL_LINE_TURN_DEG)) & (off < WALL_LINE_OFFSET) & (gap > p.wall_gap)
            & (gap <= WALL_HIDDEN_GAP * p.wall_gap) & zmeet)
    hidden = []
    if origins is not None and count is not None:
        for i, j in zip(*np.nonzero(np.triu(line, 1)), strict=True):
            h = obb_h[s[i], 0]
            ends = (h, along[i, j] - obb_h[s[j], 0]) if along[i, j] > 0 else (along[i, j] + obb_h[s[j], 0], -h)
            if _gap_hidden(s[i], s[j], *ends, cls, bmin, bmax, obb_c, yaw, count, origins, p):
                hidden.append((s[i], s[j]))
        if points_of is not None:
            hidden += _hidden_on_line(s, b[~slab[b]], cls, bmin, bmax, obb_c, obb_h, yaw, count, origins, p, gz,
                                      points_of)
    n = len(cls)
    parent = np.arange(n, dtype=np.int64)
    for i, j in zip(*np.nonzero(meet | meet.T), strict=True):
        if i < j:
            _union(parent, b[i], b[j])
    for i, j in hidden:
        _union(parent, i, j)
    root = _roots(parent)
    return root if (root != np.arange(n)).any() else None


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


def _regroup(seg, root, cls):
    """The piece map, classes and count after merging segments into their roots (numbered 0..m-1)."""
    _, dense = np.unique(root, return_inverse=True)
    merged_cls = np.zeros(int(dense.max()) + 1, dtype=np.uint8)
    merged_cls[dense] = cls
    return dense[seg], merged_cls, len(merged_cls)


@nb.njit(cache=True, parallel=True)
def _point_labels(raw, seg, seg_cls, new_id, codes, out_labels, out_codes):
    for i in nb.prange(raw.shape[0]):
        r = raw[i]
        if r < 0:
            out_labels[i] = -1
            out_codes[i] = codes[i]
        else:
            out_labels[i] = new_id[seg[r]]
            out_codes[i] = seg_cls[seg[r]]


def _settle_heaps(cls, count, heaped, rough_count, bmin, bmax, p):
    """New classes for heaps, and the segments they merge into: touching building and vegetation
    segments, each mostly made of points from cells with many direction groups, take the class
    that holds most of their points; a piece that changes class joins its largest neighbour.

    Such a heap is rubble with a few rough patches, or a crown with a few flat leaves; the
    cell rule alone splits either one between the two classes. A rough vegetation piece
    is a tree or a bush beside the rubble, not part of it: it stays. ``count``, ``heaped`` and
    ``rough_count`` are per segment: its points, those in heap cells, the rough ones (or None).
    """
    n = len(cls)
    foliage = np.zeros(n, dtype=bool)
    if rough_count is not None:
        foliage = (cls == AREA_CODES["vegetation"]) & (rough_count >= p.foliage_rough_fraction * np.maximum(count, 1))
    cand = np.flatnonzero(np.isin(cls, (AREA_CODES["building"], AREA_CODES["vegetation"]))
                          & (heaped > p.heap_fraction * np.maximum(count, 1)))
    if len(cand) < 2:
        return cls, None
    g = p.merge_gap or 0.0
    lo, hi = bmin[cand], bmax[cand]
    near = ((lo[:, None] <= hi[None] + g) & (lo[None] <= hi[:, None] + g)).all(axis=2)
    touch = near & (cls[cand][:, None] != cls[cand][None])
    parent = np.arange(n, dtype=np.int64)
    for i, j in zip(*np.nonzero(np.triu(touch, 1)), strict=True):
        _union(parent, cand[i], cand[j])
    root = _roots(parent)
    out = cls.copy()
    for r in np.unique(root[cand]):
        members = cand[root[cand] == r]
        if len(members) < 2:
            continue
        votes = {c: count[members[cls[members] == c]].sum() for c in (AREA_CODES["building"], AREA_CODES["vegetation"])}
        winner = max(votes, key=votes.get)
        out[members[~foliage[members]]] = winner
    # a piece that changed class joins the largest piece it touches that kept that class; the
    # pieces that kept their class stay apart (two rubble piles linked by a tree are two buildings)
    merged = np.arange(n, dtype=np.int64)
    changed = out[cand] != cls[cand]
    for i in np.flatnonzero(changed):
        js = np.flatnonzero(near[i] & ~changed & (out[cand] == out[cand[i]]))
        if len(js):
            _union(merged, cand[i], cand[js[np.argmax(count[cand][js])]])
    return out, _roots(merged)


def segment(xyz: np.ndarray, codes: np.ndarray, params: SegmentParams | None = None,
            heap: np.ndarray | None = None, rough: np.ndarray | None = None,
            origins: np.ndarray | None = None) -> Segments:
    """Seed-growth segmentation of a classified cloud (ASPRS ``codes`` per point).

    The paper's seed growth per class (exact, distance F), then steps of
    our own: pieces of one object are merged (boxes within ``merge_gap``
    across and ``merge_gap_z`` vertically), wall pieces are joined across
    openings (:func:`_join_walls`), heaps settle on one class
    (:func:`_settle_heaps`, with ``heap`` and ``rough`` per point from the
    area classification), and each building segment is checked by its
    shape: narrow pillars become trunks or poles (:func:`_pillars`), low
    small blocks become other (:func:`_blocks`). The refined per-point
    classes are in ``Segments.codes``. With the scanner ``origins`` (rows of
    x, y, z in the cloud's frame), a wall piece also joins a piece on its line
    (another wall piece, or the outer face of an L of walls) across a gap of
    up to three times ``wall_gap`` that no scanner could see. Last, fragments
    below ``min_points`` join the nearest segment of their class within
    ``fragment_reach``.

    Examples
    --------
    >>> import numpy as np
    >>> a = np.c_[np.linspace(0, 1, 50), np.zeros(50), np.zeros(50)]
    >>> s = segment(np.vstack([a, a + [3, 0, 0]]), np.full(100, 5), SegmentParams(min_points=10))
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
    has = raw >= 0
    cls = np.zeros(nxt, dtype=np.uint8)
    cls[raw[has]] = codes[has]
    # pieces are measured once; merging only regroups them (``seg``: piece -> segment)
    bmin0, bmax0, rmin0, rmax0, sums0 = _piece_stats(xyz, raw, codes, nxt, heap, rough, p)
    seg = np.arange(nxt, dtype=np.int64)
    m = nxt
    if m > 1 and p.merge_gap is not None:
        parent = np.arange(m, dtype=np.int64)
        _merge_boxes(np.argsort(rmin0[:, 0], kind="stable"), rmin0, rmax0, cls.astype(np.int64),
                     float(p.merge_gap), float(max(p.merge_gap, p.merge_gap_z)), parent)
        seg, cls, m = _regroup(seg, _roots(parent), cls)
    bmin, bmax, sums = _group(seg, m, bmin0, bmax0, sums0)
    cen, cnt, obb_c, obb_h, yaw = _measure(xyz, raw, seg, m, bmin, bmax, sums)
    fresh = True   # the oriented boxes are those of the current segments
    if m > 1 and p.wall_gap:
        rmin, rmax, _ = _group(seg, m, rmin0, rmax0, sums0[:, :0])
        def points_of(k, seg=seg):
            return xyz[np.isin(raw, np.flatnonzero(seg == k))]

        merged = _join_walls(cls, rmin, rmax, obb_c, obb_h, yaw, p, cnt, origins, points_of)
        if merged is not None:
            seg, cls, m = _regroup(seg, merged, cls)
            bmin, bmax, sums = _group(seg, m, bmin0, bmax0, sums0)
            cnt = sums[:, 6].astype(np.int64)
            fresh = False
    if m and heap is not None:
        cls, root = _settle_heaps(cls, cnt, sums[:, 7], sums[:, 8] if rough is not None else None, bmin, bmax, p)
        if root is not None:
            seg, cls, m = _regroup(seg, root, cls)
            bmin, bmax, sums = _group(seg, m, bmin0, bmax0, sums0)
            fresh = False
    if m and heap is not None:
        poles = _standing_in_rubble(xyz, raw, seg, cls, sums[:, 7], sums[:, 6], p)
        if poles:
            raw, seg, cls, m, bmin, bmax, sums = _split_off(xyz, raw, seg, cls, nxt, m, poles)
            fresh = False
    if not fresh:
        cen, cnt, obb_c, obb_h, yaw = _measure(xyz, raw, seg, m, bmin, bmax, sums)
    if m:
        new_cls = _pillars(cls, bmin, bmax, obb_h, p)
        new_cls[(_blocks(cls, bmin, bmax, obb_h, p) | _lines(cls, obb_h, p)) & (new_cls == cls)] = AREA_CODES["other"]
        cls = new_cls
    if m > 1 and p.fragment_reach > 0:
        small = cnt < p.min_points
        big = np.flatnonzero(~small)
        if small.any() and len(big):
            root = np.arange(m, dtype=np.int64)
            _attach_fragments(big[np.argsort(bmin[big, 0], kind="stable")], small, bmin, bmax,
                              cls.astype(np.int64), float(p.fragment_reach), root)
            if (root != np.arange(m)).any():
                # the segments are the pieces of this regrouping
                dense, cls, m = _regroup(np.arange(m), root, cls)
                seg = dense[seg]
                bmin, bmax, sums = _group(dense, m, bmin, bmax, sums)
                cen, cnt, obb_c, obb_h, yaw = _measure(xyz, raw, seg, m, bmin, bmax, sums)
    # dropping the small segments renumbers the rest; their measures stay the same
    keep = cnt >= p.min_points
    new_id = np.full(m, -1, dtype=np.int64)
    new_id[keep] = np.arange(int(keep.sum()))
    labels = np.empty(n, dtype=np.int64)
    out_codes = np.empty(n, dtype=np.uint8)
    _point_labels(raw, seg, cls, new_id, np.asarray(codes, dtype=np.uint8), labels, out_codes)
    return Segments(labels, cls[keep], cnt[keep], bmin[keep], bmax[keep], cen[keep], obb_c[keep], obb_h[keep],
                    yaw[keep], out_codes)

"""Seed growth: a point joins an object when it lies within F of one of its points and has its class.

The paper's rule, made exact and fast with a 3D grid. Points are binned in
voxels of edge F / sqrt(3), so all points of one voxel lie within F of each
other and belong to one object. Two voxels are joined when some pair of their
points is closer than F; only voxels up to two apart can hold such a pair, and
they are visited by a sweep over the sorted voxel keys with one pointer per
neighbouring grid row, so there is no hash lookup. The components of that
graph (union-find) are the objects: the same result as growing each object
point by point from a seed, without the per-point neighbour search.

The same sweep links voxels of a smooth surface for ground growth
(:func:`extractors.ground.grow_ground`), with another test per voxel pair.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from ..grid import bounds, gather_rows, sort_keys, sorted_runs

# forward neighbour rows (dx, dy) of a voxel in lexicographic (x, y, z) key order, with their dz range
_ROWS = np.array([(0, 0, 1)] + [(0, dy, -2) for dy in (1, 2)] + [(dx, dy, -2) for dx in (1, 2) for dy in range(-2, 3)],
                 dtype=np.int64)

# the two tests of VoxelLink.mode
CLOSE, SMOOTH = 0, 1


class Voxels(NamedTuple):
    """Points sorted into voxels, as :func:`voxelise` returns them."""

    order: np.ndarray   # (n,) point indices, voxel by voxel
    keys: np.ndarray    # (v,) sorted keys (x * NY + y) * NZ + z of the occupied voxels
    begin: np.ndarray   # (v,) first position of each voxel in ``order``
    end: np.ndarray     # (v,) one past its last
    dims: np.ndarray    # (3,) NX, NY, NZ


class VoxelLink(NamedTuple):
    """When two voxels are linked.

    ``mode`` CLOSE: some pair of their points (``pts``, in voxel order) lies
    within sqrt(``link2``); ``edge2`` is the squared voxel edge. ``mode``
    SMOOTH: their ``centroids`` lie within sqrt(``link2``), their mean
    ``normals`` within acos(``cos_max``), and each centroid within ``step``
    of the other's tangent plane.
    """

    mode: int
    pts: np.ndarray
    link2: float
    edge2: float
    centroids: np.ndarray
    normals: np.ndarray
    cos_max: float
    step: float


def _close_link(pts: np.ndarray, distance: float, voxel: float) -> VoxelLink:
    """Voxels linked by a pair of points closer than ``distance``."""
    none = np.zeros((1, 3))
    return VoxelLink(CLOSE, pts, distance * distance, voxel * voxel, none, none, 0.0, 0.0)


def _smooth_link(centroids: np.ndarray, normals: np.ndarray, link: float, agree_deg: float, step: float) -> VoxelLink:
    """Voxels linked as parts of one smooth surface (see :class:`VoxelLink`)."""
    return VoxelLink(SMOOTH, np.zeros((1, 3)), link * link, 0.0, centroids, normals,
                     math.cos(math.radians(agree_deg)), step)


@nb.njit(cache=True, inline="always")
def _find(parent, a):
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@nb.njit(cache=True)
def _union(parent, a, b):
    ra = _find(parent, a)
    rb = _find(parent, b)
    if ra != rb:
        parent[max(ra, rb)] = min(ra, rb)


@nb.njit(cache=True)
def _roots(parent):
    """Each element's root, in place: the smallest index of its set."""
    for a in range(parent.shape[0]):
        parent[a] = _find(parent, a)
    return parent


@nb.njit(cache=True, inline="always")
def _out_of_reach(dx, dy, dz, link):
    # the nearest two points of voxels this far apart can be: no pair of theirs can link
    gx = max(abs(dx) - 1, 0)
    gy = max(abs(dy) - 1, 0)
    gz = max(abs(dz) - 1, 0)
    return gx + gy + gz > 0 and (gx * gx + gy * gy + gz * gz) * link.edge2 >= link.link2


@nb.njit(cache=True, inline="always")
def _close_pair(a, b, vox, link):
    pts = link.pts
    for i in range(vox.begin[a], vox.end[a]):
        for j in range(vox.begin[b], vox.end[b]):
            ex = pts[i, 0] - pts[j, 0]
            ey = pts[i, 1] - pts[j, 1]
            ez = pts[i, 2] - pts[j, 2]
            if ex * ex + ey * ey + ez * ez < link.link2:
                return True
    return False


@nb.njit(cache=True, inline="always")
def _smooth_pair(a, b, link):
    cv = link.centroids
    nv = link.normals
    ex = cv[b, 0] - cv[a, 0]
    ey = cv[b, 1] - cv[a, 1]
    ez = cv[b, 2] - cv[a, 2]
    if ex * ex + ey * ey + ez * ez >= link.link2:
        return False
    if nv[a, 0] * nv[b, 0] + nv[a, 1] * nv[b, 1] + nv[a, 2] * nv[b, 2] < link.cos_max:
        return False
    da = abs(ex * nv[a, 0] + ey * nv[a, 1] + ez * nv[a, 2])
    db = abs(ex * nv[b, 0] + ey * nv[b, 1] + ez * nv[b, 2])
    return da <= link.step and db <= link.step


@nb.njit(cache=True)
def _link_voxels(vox, link, parent, reach=2):
    """Union (in ``parent``) the voxels of ``vox`` that ``link`` links.

    Only voxels up to ``reach`` (1 or 2) apart on each axis are visited; the
    keys' shift by 2 (see :func:`voxelise`) keeps those neighbours from wrapping.
    """
    keys = vox.keys
    nvox = keys.shape[0]
    nrow = _ROWS.shape[0]
    ptr = np.zeros(nrow, dtype=np.int64)
    ny = vox.dims[1]
    nz = vox.dims[2]
    for a in range(nvox):
        for r in range(nrow):
            dx = _ROWS[r, 0]
            dy = _ROWS[r, 1]
            if abs(dx) > reach or abs(dy) > reach:
                continue
            dz0 = _ROWS[r, 2] if _ROWS[r, 2] > 0 else -reach
            base = keys[a] + (dx * ny + dy) * nz
            # the row's pointer only moves forward: the rows of later voxels start later
            p = ptr[r]
            while p < nvox and keys[p] < base + dz0:
                p += 1
            ptr[r] = p
            while p < nvox and keys[p] <= base + reach:
                b = p
                p += 1
                if link.mode == CLOSE and _out_of_reach(dx, dy, keys[b] - base, link):
                    continue
                ra = _find(parent, a)
                rb = _find(parent, b)
                if ra == rb:
                    continue
                if _close_pair(a, b, vox, link) if link.mode == CLOSE else _smooth_pair(a, b, link):
                    parent[max(ra, rb)] = min(ra, rb)


@nb.njit(cache=True, parallel=True)
def _voxel_keys(xyz, lo, voxel, dims, out):
    inv = 1.0 / voxel
    for i in nb.prange(xyz.shape[0]):
        ix = np.int64((xyz[i, 0] - lo[0]) * inv) + 2
        iy = np.int64((xyz[i, 1] - lo[1]) * inv) + 2
        iz = np.int64((xyz[i, 2] - lo[2]) * inv) + 2
        out[i] = (ix * dims[1] + iy) * dims[2] + iz


def voxelise(xyz: np.ndarray, voxel: float) -> Voxels:
    """Sort points into cubic voxels.

    Parameters
    ----------
    xyz : (N, 3) float array
        Point coordinates in metres.
    voxel : float
        Voxel edge in metres; the grid starts at the points' minimum.

    Returns
    -------
    voxels : Voxels
        A named tuple ``(order, keys, begin, end, dims)``: the points of the
        ``v``-th occupied voxel are ``xyz[order[begin[v]:end[v]]]``, in input
        order; ``keys`` are the sorted voxel keys ``(x * NY + y) * NZ + z`` of
        the voxel coordinates shifted by 2, so that the neighbours two voxels
        away never wrap; ``dims`` is ``(NX, NY, NZ)``.

    Examples
    --------
    >>> pts = np.array([[0.0, 0, 0], [5.0, 0, 0], [0.5, 0.5, 0.5]])
    >>> v = voxelise(pts, 1.0)
    >>> v.order.tolist(), v.begin.tolist(), v.end.tolist()
    ([0, 2, 1], [0, 2], [2, 3])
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
    return Voxels(order, vkeys, starts[:-1], starts[1:], dims)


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
    """Label each point with its connected component, where points closer than ``distance`` connect.

    Parameters
    ----------
    xyz : (N, 3) float array
        Point coordinates in metres.
    distance : float
        Two points closer than this (m) are in one component (the paper's F).

    Returns
    -------
    labels : (N,) int64 array
        Component of each point, 0..m-1, numbered by first appearance in input order.

    Examples
    --------
    >>> pts = np.array([[0.0, 0, 0], [0.1, 0, 0], [5, 5, 5], [0.25, 0, 0]])
    >>> point_components(pts, 0.2).tolist()
    [0, 0, 1, 0]
    """
    xyz = np.ascontiguousarray(xyz, dtype=np.float64)
    n = len(xyz)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    voxel = distance / math.sqrt(3.0) * (1.0 - 1e-9)
    vox = voxelise(xyz, voxel)
    link = _close_link(gather_rows(xyz, vox.order), distance, voxel)
    parent = np.arange(len(vox.keys), dtype=np.int64)
    # touching voxels first: they join most of an object, so the costlier pairs two voxels
    # apart are then mostly in one component already and skipped
    for reach in (1, 2):
        _link_voxels(vox, link, parent, reach)
    root = _roots(parent)
    labels = np.empty(n, dtype=np.int64)
    _scatter_roots(vox.order, vox.begin, vox.end, root, labels)
    return _first_appearance(labels)

"""Ground growth: the ground grows from the seed over smooth, upward-facing surfaces.

Our extension of the paper, for hills and rubble, where one plane fails.
The seed growth of segmentation (:mod:`extractors.segment.grow`) links
voxels here by another test: their centroids lie within ``link`` of each
other, their mean normals differ by less than E, and each centroid lies
within ``step`` of the other's tangent plane. Walls, kerbs and rubble edges
break that chain.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..grid import gather_rows
from ..segment.grow import _link_voxels, _roots, _smooth_link, point_components, voxelise


@nb.njit(cache=True)
def _voxel_means(pts, nrm, begin, end, cv, nv):
    for v in range(begin.shape[0]):
        sx = sy = sz = 0.0
        ax = ay = az = 0.0
        for i in range(begin[v], end[v]):
            sx += pts[i, 0]
            sy += pts[i, 1]
            sz += pts[i, 2]
            ax += nrm[i, 0]
            ay += nrm[i, 1]
            az += nrm[i, 2]
        k = end[v] - begin[v]
        cv[v, 0] = sx / k
        cv[v, 1] = sy / k
        cv[v, 2] = sz / k
        norm = math.sqrt(ax * ax + ay * ay + az * az)
        if norm > 0:
            nv[v, 0] = ax / norm
            nv[v, 1] = ay / norm
            nv[v, 2] = az / norm


@nb.njit(cache=True)
def _grown(idx, begin, end, root, seed_mask, nrm, nv, cos_agree, out):
    nvox = begin.shape[0]
    has_seed = np.zeros(nvox, dtype=np.bool_)
    for v in range(nvox):
        for t in range(begin[v], end[v]):
            if seed_mask[idx[t]]:
                has_seed[root[v]] = True
                break
    for v in range(nvox):
        if not has_seed[root[v]]:
            continue
        for t in range(begin[v], end[v]):
            i = idx[t]
            # a point joins only when its own normal agrees with its voxel's (keeps wall feet and leaves out)
            c = nrm[t, 0] * nv[v, 0] + nrm[t, 1] * nv[v, 1] + nrm[t, 2] * nv[v, 2]
            if c >= cos_agree or seed_mask[i]:
                out[i] = True


def grow_ground(xyz: np.ndarray, up_normals: np.ndarray, seed_mask: np.ndarray, *, voxel: float = 0.25,
                link: float = 0.6, step: float = 0.15, agree_deg: float = 15.0,
                max_slope_deg: float = 50.0) -> np.ndarray:
    """Grow the ground from the seed points over smooth, upward-facing surfaces.

    The points are binned in voxels; two voxels up to two apart are linked when their centroids
    lie within ``link``, their mean normals differ by less than ``agree_deg`` and each centroid
    lies within ``step`` of the other's tangent plane. The ground is the voxels linked to a seed
    point, less the points (other than seed points) whose own normal differs from their voxel's
    by ``2 * agree_deg`` or more: that keeps the feet of walls out. Walls, kerbs and rubble
    edges stop it.

    Parameters
    ----------
    xyz : (N, 3) float array
        Point coordinates in metres.
    up_normals : (N, 3) float array
        Unit normals flipped to point up.
    seed_mask : (N,) bool array
        The seed points (see :func:`extractors.ground.ground_seed`).
    voxel : float, optional
        Voxel edge, m.
    link : float, optional
        Largest distance between linked voxel centroids, m (at most two voxels).
    step : float, optional
        Largest offset of a voxel centroid from its neighbour's tangent plane, m.
    agree_deg : float, optional
        E: largest angle between linked voxels' mean normals, degrees.
    max_slope_deg : float, optional
        Points whose normal is steeper than this (degrees from the vertical) are never ground.

    Returns
    -------
    ground : (N,) bool array
        The grown ground, the seed points included.

    Examples
    --------
    A terrace 1 m above the ground is not reached from a seed on the ground:

    >>> xy = np.mgrid[0:5:0.1, 0:5:0.1].reshape(2, -1).T
    >>> xyz = np.c_[xy, np.where(xy[:, 0] > 3, 1.0, 0.0)]
    >>> up = np.tile([0, 0, 1.0], (len(xyz), 1))
    >>> seed = np.zeros(len(xyz), dtype=bool)
    >>> seed[0] = True
    >>> ground = grow_ground(xyz, up, seed)
    >>> bool(np.array_equal(ground, xy[:, 0] <= 3))
    True
    """
    cand = np.flatnonzero((up_normals[:, 2] >= math.cos(math.radians(max_slope_deg))) | seed_mask)
    out = np.zeros(len(xyz), dtype=bool)
    if len(cand) == 0:
        return out
    vox = voxelise(gather_rows(xyz, cand), voxel)
    idx = cand[vox.order]
    pts = gather_rows(xyz, idx)
    nrm = gather_rows(up_normals, idx)
    nvox = len(vox.keys)
    cv = np.zeros((nvox, 3))
    nv = np.zeros((nvox, 3))
    _voxel_means(pts, nrm, vox.begin, vox.end, cv, nv)
    # voxels up to two apart are visited: the link distance cannot exceed that reach
    parent = np.arange(nvox, dtype=np.int64)
    _link_voxels(vox, _smooth_link(cv, nv, min(link, 2 * voxel), agree_deg, step), parent, 2)
    root = _roots(parent)
    _grown(idx, vox.begin, vox.end, root, seed_mask, nrm, nv, math.cos(math.radians(2 * agree_deg)), out)
    return out


def connected_to(xyz: np.ndarray, mask: np.ndarray, seed: np.ndarray, distance: float) -> np.ndarray:
    """The points of ``mask`` connected to a seed point through ``mask`` points closer than ``distance``.

    Parameters
    ----------
    xyz : (N, 3) float array
        Point coordinates in metres.
    mask : (N,) bool array
        The points that may connect.
    seed : (N,) bool array
        The seed points; those outside ``mask`` are ignored.
    distance : float
        Two points closer than this (m) connect.

    Returns
    -------
    connected : (N,) bool array
        The points of ``mask`` in a component that holds a seed point.

    Examples
    --------
    >>> xyz = np.array([[0, 0, 0], [0.5, 0, 0], [5, 0, 0]], float)
    >>> connected_to(xyz, np.ones(3, bool), np.array([True, False, False]), 1.0).tolist()
    [True, True, False]
    """
    idx = np.flatnonzero(mask)
    out = np.zeros(len(xyz), dtype=bool)
    if len(idx) == 0 or not (seed & mask).any():
        return out
    lab = point_components(xyz[idx], distance)
    seeded = np.zeros(int(lab.max()) + 1, dtype=bool)
    seeded[lab[seed[idx]]] = True
    out[idx[seeded[lab]]] = True
    return out

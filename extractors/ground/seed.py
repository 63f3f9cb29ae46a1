"""The paper's ground seed: a RANSAC plane on the most populous group of upward normals.

The points within A of the plane whose normals agree with it (within E)
are the seed. Unlike the paper, the plane chosen is not the one with the
most inliers but the lowest well supported one (see :func:`ground_seed`).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

# A plane is clear of the terrain when at most this share of the points lies more than A below it.
MAX_BELOW = 0.03
# Without a clear plane, the lowest of those with at least this share of the best plane's inliers.
WELL_SUPPORTED = 0.1
# Triples are drawn among an anchor's nearest sample points, so that they lie on one surface.
NEIGHBOURS = 32


def _plane_through(p):
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    norm = np.linalg.norm(n, axis=1)
    ok = norm > 1e-12
    n[ok] /= norm[ok, None]
    n[n[:, 2] < 0] *= -1
    d = -np.einsum("ij,ij->i", n, p[:, 0])
    return n, d, ok


def ground_seed(xyz: np.ndarray, normals: np.ndarray, bins: np.ndarray, *, distance: float = 0.3,
                agree_deg: float = 15.0, iterations: int = 200, seed: int = 0, sample: int = 60000):
    """The paper's ground seed: a RANSAC plane on the largest group of upward normals, and the
    points near it whose normals agree with it.

    Ground is the lowest surface: the plane chosen is the best supported one with at most 3 %
    of the points more than ``distance`` below it, or, when every plane cuts the terrain (a
    hillside), the lowest of the well supported ones. In an airborne scan of a dense town roofs
    outnumber the ground, and the plain inlier count picks a roof.

    Parameters
    ----------
    xyz : (N, 3) float array
        Point coordinates in metres.
    normals : (N, 3) float array
        Unit normals flipped to point up.
    bins : (N,) int array
        Direction bin of each normal (see :func:`extractors.area.bin_normals`); the most
        populous bin among the upward normals is the group the planes are drawn from.
    distance : float, optional
        A: largest distance (m) of a seed point from the plane.
    agree_deg : float, optional
        E: largest angle (degrees) between a seed point's normal and the plane's, and
        between the plane and the vertical.
    iterations : int, optional
        Planes tried.
    seed : int, optional
        Random seed.
    sample : int, optional
        Points drawn (with replacement) from the group and from the cloud to score the planes.

    Returns
    -------
    mask : (N,) bool array
        The seed points.
    normal : (3,) float array
        Unit normal of the plane, pointing up.
    d : float
        Offset of the plane: ``normal @ x + d = 0`` on it.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> xyz = np.c_[rng.uniform(0, 10, (500, 2)), np.zeros(500)]
    >>> up = np.tile([0, 0, 1.0], (500, 1))
    >>> mask, normal, d = ground_seed(xyz, up, np.zeros(500, dtype=np.int64))
    >>> bool(mask.all()), normal.tolist(), abs(d)
    (True, [0.0, 0.0, 1.0], 0.0)
    """
    up = normals[:, 2] >= math.cos(math.radians(agree_deg))
    if up.sum() < 3:
        return _no_seed(len(xyz))
    counts = np.bincount(bins[up])
    group = np.flatnonzero(up & (bins == np.argmax(counts)))
    rng = np.random.default_rng(seed)
    # samples with replacement: a repeated point changes nothing for RANSAC, and drawing
    # without replacement from millions costs a permutation
    gsample = xyz[group[rng.integers(0, len(group), min(sample, len(group)))]]
    allsample = xyz[rng.integers(0, len(xyz), min(sample, len(xyz)))]
    n, d = _candidate_planes(gsample, rng, iterations, agree_deg)
    if len(n) == 0:
        return _no_seed(len(xyz))
    best = _lowest_supported(gsample, allsample, n, d, distance)
    nb_, db = _refine(gsample, n[best], d[best], distance)
    mask = np.empty(len(xyz), dtype=bool)
    _near_plane(xyz, normals, nb_, float(db), float(distance), math.cos(math.radians(agree_deg)), mask)
    return mask, nb_, float(db)


def _no_seed(n):
    """No seed point, and the horizontal plane through the origin."""
    return np.zeros(n, bool), np.array([0.0, 0.0, 1.0]), 0.0


def _candidate_planes(gsample, rng, iterations, agree_deg):
    """Planes (unit normals pointing up, offsets) through triples of nearby sample points, those
    within ``agree_deg`` of horizontal."""
    from scipy.spatial import cKDTree

    # local triples lie on one surface; half start among the lowest points, where ground is
    k = min(NEIGHBOURS, len(gsample))
    low = np.argsort(gsample[:, 2])[: max(3, len(gsample) // 10)]
    anchors = np.r_[rng.choice(low, iterations // 2), rng.integers(0, len(gsample), iterations - iterations // 2)]
    _, near = cKDTree(gsample).query(gsample[anchors], k=k)
    near = np.asarray(near).reshape(len(anchors), k)
    pick = near[np.arange(len(anchors))[:, None], rng.integers(1 if k > 1 else 0, k, (len(anchors), 2))]
    n, d, ok = _plane_through(gsample[np.c_[anchors, pick]])
    ok &= n[:, 2] >= math.cos(math.radians(agree_deg))
    return n[ok], d[ok]


def _lowest_supported(gsample, allsample, n, d, distance):
    """Index of the ground plane among the candidates ``n``, ``d``."""
    inliers = np.empty(len(n), dtype=np.int64)
    below_count = np.empty(len(n), dtype=np.int64)
    _plane_support(gsample, allsample, n, d, float(distance), inliers, below_count)
    below = below_count / len(allsample)
    # ground is the lowest surface: the best supported plane with (almost) nothing below it, else,
    # among the well supported planes, the lowest (on a hillside every plane cuts the terrain)
    clear = below <= MAX_BELOW
    if clear.any():
        return int(np.argmax(np.where(clear, inliers, -1)))
    supported = inliers >= WELL_SUPPORTED * inliers.max()
    return int(np.argmin(np.where(supported, below, np.inf)))


def _refine(gsample, n, d, distance):
    """The plane fitted by least squares to the sample points within ``distance`` of ``n``, ``d``."""
    inl = gsample[np.abs(gsample @ n + d) <= distance]
    if len(inl) >= 3:
        c = inl.mean(axis=0)
        w, v = np.linalg.eigh(np.cov((inl - c).T))
        n = v[:, 0] * (1 if v[2, 0] >= 0 else -1)
        d = -float(n @ c)
    return n, d


@nb.njit(cache=True, parallel=True)
def _plane_support(gsample, allsample, n, d, distance, inliers, below):
    """Per plane: group points within ``distance``, and all points farther than it below the plane."""
    for k in nb.prange(n.shape[0]):
        a, b, c, e = n[k, 0], n[k, 1], n[k, 2], d[k]
        m = 0
        for i in range(gsample.shape[0]):
            m += abs(gsample[i, 0] * a + gsample[i, 1] * b + gsample[i, 2] * c + e) <= distance
        inliers[k] = m
        m = 0
        for i in range(allsample.shape[0]):
            m += (allsample[i, 0] * a + allsample[i, 1] * b + allsample[i, 2] * c + e) < -distance
        below[k] = m


@nb.njit(cache=True, parallel=True)
def _near_plane(xyz, normals, n, d, distance, cos_agree, out):
    for i in nb.prange(xyz.shape[0]):
        out[i] = (abs(xyz[i, 0] * n[0] + xyz[i, 1] * n[1] + xyz[i, 2] * n[2] + d) <= distance
                  and normals[i, 0] * n[0] + normals[i, 1] * n[1] + normals[i, 2] * n[2] >= cos_agree)

"""The ground step of area classification: the paper's seed plane, ground growth, and a lowest-surface filter.

- :func:`ground_seed`: the paper's seed, a RANSAC plane on the most populous
  group of upward normals, and the points within A of it whose normals agree.
- :func:`grow_ground`: grows the ground from the seed over smooth surfaces
  (our extension for hills and rubble, where one plane fails).
- :func:`surface_ground`: the ground as the lowest smooth surface, found by a
  progressive morphological opening of the minimum-elevation grid with a slope
  limit (the idea of Pingel et al. 2013, SMRF), for airborne scans and steep
  built-up slopes, where normals alone do not tell a roof from a hillside.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .grid import gather_rows
from .segment.grow import _link_voxels, _roots, point_components, smooth_link, voxelise

# ---------------------------------------------------------------------------
# Ground seed
# ---------------------------------------------------------------------------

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
    """The paper's ground seed: (mask of seed points, plane normal, plane offset d with n.x + d = 0).

    ``bins`` are the direction bins of the (upward-flipped) normals.
    """
    up = normals[:, 2] >= math.cos(math.radians(agree_deg))
    if up.sum() < 3:
        return np.zeros(len(xyz), bool), np.array([0.0, 0.0, 1.0]), 0.0
    counts = np.bincount(bins[up])
    group = np.flatnonzero(up & (bins == np.argmax(counts)))
    rng = np.random.default_rng(seed)
    # samples with replacement: a repeated point changes nothing for RANSAC, and drawing
    # without replacement from millions costs a permutation
    gsample = xyz[group[rng.integers(0, len(group), min(sample, len(group)))]]
    allsample = xyz[rng.integers(0, len(xyz), min(sample, len(xyz)))]
    # local triples lie on one surface; half start among the lowest points, where ground is
    from scipy.spatial import cKDTree

    k = min(32, len(gsample))
    low = np.argsort(gsample[:, 2])[: max(3, len(gsample) // 10)]
    anchors = np.r_[rng.choice(low, iterations // 2), rng.integers(0, len(gsample), iterations - iterations // 2)]
    _, near = cKDTree(gsample).query(gsample[anchors], k=k)
    near = np.asarray(near).reshape(len(anchors), k)
    pick = near[np.arange(len(anchors))[:, None], rng.integers(1 if k > 1 else 0, k, (len(anchors), 2))]
    tri = gsample[np.c_[anchors, pick]]
    n, d, ok = _plane_through(tri)
    ok &= n[:, 2] >= math.cos(math.radians(agree_deg))
    if not ok.any():
        return np.zeros(len(xyz), bool), np.array([0.0, 0.0, 1.0]), 0.0
    n, d = n[ok], d[ok]
    inliers = np.empty(len(n), dtype=np.int64)
    below_count = np.empty(len(n), dtype=np.int64)
    _plane_support(gsample, allsample, n, d, float(distance), inliers, below_count)
    below = below_count / len(allsample)
    # ground is the lowest surface: the best supported plane with (almost) nothing below it, else,
    # among the well supported planes, the lowest (on a hillside every plane cuts the terrain)
    clear = below <= 0.03
    if clear.any():
        best = int(np.argmax(np.where(clear, inliers, -1)))
    else:
        supported = inliers >= 0.1 * inliers.max()
        best = int(np.argmin(np.where(supported, below, np.inf)))
    nb_, db = n[best], d[best]
    # least-squares refinement on the inliers
    inl = gsample[np.abs(gsample @ nb_ + db) <= distance]
    if len(inl) >= 3:
        c = inl.mean(axis=0)
        w, v = np.linalg.eigh(np.cov((inl - c).T))
        nb_ = v[:, 0] * (1 if v[2, 0] >= 0 else -1)
        db = -float(nb_ @ c)
    mask = np.empty(len(xyz), dtype=bool)
    _near_plane(xyz, normals, nb_, float(db), float(distance), math.cos(math.radians(agree_deg)), mask)
    return mask, nb_, float(db)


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


# ---------------------------------------------------------------------------
# Ground growth over voxels
# ---------------------------------------------------------------------------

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
    """Grow the ground from the seed points over smooth, upward-facing surfaces; returns the ground mask."""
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
    _link_voxels(vox, smooth_link(cv, nv, min(link, 2 * voxel), agree_deg, step), parent, 2)
    root = _roots(parent)
    _grown(idx, vox.begin, vox.end, root, seed_mask, nrm, nv, math.cos(math.radians(2 * agree_deg)), out)
    return out


# ---------------------------------------------------------------------------
# Lowest-surface ground
# ---------------------------------------------------------------------------

def _inpaint(z: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Fill the invalid cells of a grid: linear interpolation inside the valid cells' hull, nearest outside."""
    if valid.all() or not valid.any():
        return z
    from scipy.interpolate import griddata

    known = np.argwhere(valid)
    holes = np.argwhere(~valid)
    out = z.copy()
    lin = griddata(known, z[valid], holes, method="linear")
    if np.isnan(lin).any():
        from scipy import ndimage

        _, (ii, jj) = ndimage.distance_transform_edt(~valid, return_indices=True)
        near = z[ii, jj][~valid]
        lin = np.where(np.isnan(lin), near, lin)
    out[~valid] = lin
    return out


def _disk(r: int) -> np.ndarray:
    y, x = np.ogrid[-r:r + 1, -r:r + 1]
    return x * x + y * y <= r * r


def _erode_disk(z: np.ndarray, r: int) -> np.ndarray:
    """Grey erosion with the disk of radius r (as ``_disk``), edges reflected as scipy.ndimage does.

    One 1D minimum filter per row offset, as wide as the disk's chord there:
    O(cells x r) instead of O(cells x r^2), which is what makes the openings
    up to a 24 m window affordable on 1 m cells and several grid phases.
    """
    from scipy import ndimage

    n = z.shape[0]
    padded = np.pad(z, ((r, r), (0, 0)), mode="symmetric")
    out = np.full_like(z, np.inf)
    for dy in range(-r, r + 1):
        half = math.isqrt(r * r - dy * dy)
        rows = padded[r + dy:r + dy + n]
        np.minimum(out, ndimage.minimum_filter1d(rows, 2 * half + 1, axis=1, mode="reflect"), out=out)
    return out


def open_disk(z: np.ndarray, r: int) -> np.ndarray:
    """Grey opening with the disk of radius ``r`` cells, edges reflected.

    Equal to ``ndimage.grey_opening`` with the ``_disk(r)`` footprint wherever
    the disk fits in the grid; where it does not, scipy's result changes from
    call to call (it reads past the array), this one does not.
    """
    return -_erode_disk(-_erode_disk(z, r), r)


def _lowest_surface(xyz: np.ndarray, lo: np.ndarray, cell: float, slope: float, window: float):
    """The ground surface and its slope at each point, on the grid of ``cell`` starting at ``lo`` (x, y)."""
    from scipy import ndimage

    ij = np.floor((xyz[:, :2] - lo) / cell).astype(np.int64)
    shape = tuple(ij.max(axis=0) + 1)
    if shape[0] * shape[1] > 50_000_000:
        raise ValueError(f"surface grid of {shape} cells of {cell} m is too large; use a larger cell")
    zmin = np.full(shape, np.inf)
    np.minimum.at(zmin, (ij[:, 0], ij[:, 1]), xyz[:, 2])
    valid = np.isfinite(zmin)
    zmin = _inpaint(np.where(valid, zmin, 0.0), valid)
    surf = zmin
    objects = np.zeros(shape, dtype=bool)
    for r in range(1, int(math.ceil(window / cell)) + 1):
        opened = open_disk(surf, r)
        objects |= (surf - opened) > slope * r * cell
        surf = opened
    keep = valid & ~objects
    if not keep.any():
        return None
    ground = _inpaint(np.where(keep, zmin, 0.0), keep)
    gy, gx = np.gradient(ground, cell)
    local_slope = np.hypot(gx, gy)
    coords = ((xyz[:, :2] - lo) / cell - 0.5).T
    return (ndimage.map_coordinates(ground, coords, order=1, mode="nearest"),
            ndimage.map_coordinates(local_slope, coords, order=1, mode="nearest"))


def surface_ground(xyz: np.ndarray, *, cell: float = 1.0, slope: float = 0.15, window: float = 24.0,
                   threshold: float = 0.3, slope_scale: float = 1.5, phases: int = 3) -> np.ndarray:
    """Ground mask: points within ``threshold + slope_scale * local slope`` (m) above the lowest smooth surface.

    The minimum elevation per ``cell`` is opened with disks of growing radius
    up to ``window`` (m, the largest building); a cell that drops by more than
    ``slope`` times the radius is an object. The ground surface is
    interpolated from the remaining cells. Where the grid starts decides which
    points share a cell, and so moves the result (ISPRS sample 11: 8.3 to 9.3 %
    total error over 9 grid starts, 8.1 to 8.6 % with 3 x 3 phases): the surface is
    the mean of those found on ``phases`` x ``phases`` grids shifted by
    1/``phases`` of a cell in x and y.
    """
    if not cell > 0 or not window > 0:
        raise ValueError(f"surface cell and window must be positive, got {cell} and {window}")
    if phases < 1:
        raise ValueError(f"surface phases must be at least 1, got {phases}")
    lo = xyz[:, :2].min(axis=0)
    zg = np.zeros(len(xyz))
    sg = np.zeros(len(xyz))
    found = 0
    for a in range(phases):
        for b in range(phases):
            surface = _lowest_surface(xyz, lo - cell * np.array([a, b]) / phases, cell, slope, window)
            if surface is not None:
                zg += surface[0]
                sg += surface[1]
                found += 1
    if found == 0:
        return np.zeros(len(xyz), dtype=bool)
    return xyz[:, 2] - zg / found <= threshold + slope_scale * sg / found


def connected_to(xyz: np.ndarray, mask: np.ndarray, seed: np.ndarray, distance: float) -> np.ndarray:
    """The points of ``mask`` connected to a seed point through ``mask`` points closer than ``distance``."""
    idx = np.flatnonzero(mask)
    out = np.zeros(len(xyz), dtype=bool)
    if len(idx) == 0 or not (seed & mask).any():
        return out
    lab = point_components(xyz[idx], distance)
    seeded = np.zeros(int(lab.max()) + 1, dtype=bool)
    seeded[lab[seed[idx]]] = True
    out[idx[seeded[lab]]] = True
    return out

"""Cell classification: building, vegetation or other for each grid cell, from its direction groups.

The paper's phase 3, on a 2D grid (B x B columns) or a 3D grid (B x B x H
cells), for cells with at least ``min_cell_points`` points (the others are
left to the correction). A group is one direction bin (see
:mod:`.directions`); it is dominating above 50 % of the cell's points, major
from C to 50 %. C is 20 % on the 2D grid and 30 % on the 3D grid.

- 2D grid: building when a dominating or major group exists and a RANSAC
  plane through that group's points agrees with its direction;
- 3D grid: building when a dominating or major group exists;
- otherwise vegetation when there are more than D groups, else other.

With a rough mask (foliage-like neighbourhoods), a cell of many groups is
vegetation only when enough of its points are rough; on smooth faces it is
a heap of slabs, i.e. rubble, and building.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from ..pointcloud import ASPRS_BUILDING, ASPRS_GROUND, ASPRS_OTHER, ASPRS_VEGETATION

# cell classes, in this order on the cell grids
C_NONE, C_GROUND, C_BUILDING, C_VEGETATION, C_OTHER = 0, 1, 2, 3, 4
CELL_TO_ASPRS = np.array([ASPRS_OTHER, ASPRS_GROUND, ASPRS_BUILDING, ASPRS_VEGETATION, ASPRS_OTHER], dtype=np.uint8)
# cells in the area grid at most: each holds its histogram figures and class in memory
MAX_CELLS = 200_000_000


class CellPoints(NamedTuple):
    """Points sorted by cell: those of cell ``c`` are ``order[bounds[c]:bounds[c + 1]]``."""

    order: np.ndarray
    bounds: np.ndarray


class Histograms(NamedTuple):
    """Per cell: what its direction histograms say (see :func:`_histogram_cells`)."""

    total: np.ndarray     # int64 points
    top: np.ndarray       # int64 points in the largest group over both binnings
    top_bin: np.ndarray   # int64 its bin
    turned: np.ndarray    # bool whether it is a bin of the turned binning
    groups: np.ndarray    # int64 bins of the first binning with at least min_group points
    rough: np.ndarray     # float64 fraction of rough points


class Ransac(NamedTuple):
    """The 2D grid's plane check: inlier distance (m), cosine of the largest angle between the
    plane and the group's mean normal, planes tried and the random seed."""

    distance: float
    cos_agree: float
    iterations: int
    seed: int


@nb.njit(cache=True, parallel=True)
def _flat_cells(xyz, lo, cell, height, shapes, factors, out):
    # the cells f times as large hold index // f (floor(floor(t) / f) = floor(t / f)), so one
    # division per axis serves every grid
    for i in nb.prange(xyz.shape[0]):
        a = min(np.int64((xyz[i, 0] - lo[0]) / cell), shapes[0, 0] - 1)
        b = min(np.int64((xyz[i, 1] - lo[1]) / cell), shapes[0, 1] - 1)
        c = min(np.int64((xyz[i, 2] - lo[2]) / height), shapes[0, 2] - 1) if height > 0 else 0
        for g in range(factors.shape[0]):
            f = factors[g]
            out[g, i] = ((a // f) * shapes[g, 1] + b // f) * shapes[g, 2] + (c // f if height > 0 else 0)


def _cell_index(xyz, lo, cell, height, hi, factors=(1,)):
    """Flat cell index of each point and the grid shape, for cells ``factors`` times ``cell`` (one row
    and shape each); ``height`` None makes columns (2D grid)."""
    span = np.floor(np.array([(hi[0] - lo[0]) / cell, (hi[1] - lo[1]) / cell,
                              0.0 if height is None else (hi[2] - lo[2]) / height])).astype(np.int64)
    f = np.asarray(factors, dtype=np.int64)
    shapes = span[None, :] // f[:, None] + 1
    if height is None:
        shapes[:, 2] = 1
    if float(np.prod(shapes[0].astype(float))) > MAX_CELLS:
        raise ValueError(f"area grid of {tuple(shapes[0])} cells is too large; use larger cells")
    flat = np.empty((len(f), len(xyz)), dtype=np.int64)
    _flat_cells(xyz, lo, float(cell), -1.0 if height is None else float(height), shapes, f, flat)
    return flat, shapes


@nb.njit(cache=True)
def _counting_order(keys, ncell):
    counts = np.zeros(ncell + 1, dtype=np.int64)
    for i in range(keys.shape[0]):
        counts[keys[i] + 1] += 1
    for c in range(ncell):
        counts[c + 1] += counts[c]
    start = counts[:-1].copy()
    order = np.empty(keys.shape[0], dtype=np.int64)
    for i in range(keys.shape[0]):
        order[start[keys[i]]] = i
        start[keys[i]] += 1
    return order, counts


@nb.njit(cache=True, parallel=True)
def _histogram_cells(cells, dirs, rough, min_group, out):
    """Per cell: points, the largest group over both binnings (its bin and binning), the group
    count and the rough fraction, into ``out`` (Histograms)."""
    # fields one by one: numba's parfors lose the writes to arrays unpacked from a tuple
    order = cells.order
    bounds = cells.bounds
    bins = dirs.bins
    bins2 = dirs.bins2
    nbins = dirs.nbins
    total = out.total
    top_count = out.top
    top_bin = out.top_bin
    turned = out.turned
    groups = out.groups
    rough_frac = out.rough
    for c in nb.prange(bounds.shape[0] - 1):
        n = bounds[c + 1] - bounds[c]
        total[c] = n
        if n == 0:
            continue
        h = np.zeros(nbins, dtype=np.int64)
        h2 = np.zeros(nbins, dtype=np.int64)
        nr = 0
        for t in range(bounds[c], bounds[c + 1]):
            h[bins[order[t]]] += 1
            h2[bins2[order[t]]] += 1
            nr += rough[order[t]]
        rough_frac[c] = nr / n
        top = 0
        best = -1
        second = False
        k = 0
        for b in range(nbins):
            if h[b] >= min_group:
                k += 1
            if h[b] > top:
                top = h[b]
                best = b
                second = False
            if h2[b] > top:
                top = h2[b]
                best = b
                second = True
        top_count[c] = top
        top_bin[c] = best
        turned[c] = second
        groups[c] = k


@nb.njit(cache=True, inline="always")
def _top_group(c, cells, dirs, top_bin, turned, normals, idx):
    """The points of cell ``c``'s largest group (into ``idx``), their count and summed normal."""
    m = 0
    mx = my = mz = 0.0
    for t in range(cells.bounds[c], cells.bounds[c + 1]):
        i = cells.order[t]
        if (dirs.bins2[i] if turned[c] else dirs.bins[i]) == top_bin[c]:
            idx[m] = i
            m += 1
            mx += normals[i, 0]
            my += normals[i, 1]
            mz += normals[i, 2]
    return m, mx, my, mz


@nb.njit(cache=True, inline="always")
def _inliers(idx, m, xyz, a, nx, ny, nz, distance):
    inl = 0
    for t in range(m):
        j = idx[t]
        if abs((xyz[j, 0] - xyz[a, 0]) * nx + (xyz[j, 1] - xyz[a, 1]) * ny
               + (xyz[j, 2] - xyz[a, 2]) * nz) <= distance:
            inl += 1
    return inl


@nb.njit(cache=True, inline="always")
def _best_support(idx, m, xyz, mx, my, mz, ransac):
    """Most inliers of a plane through three random points of ``idx[:m]`` that agrees with the
    unit mean normal (mx, my, mz)."""
    best = 0
    for _ in range(ransac.iterations):
        a = idx[np.random.randint(m)]
        b = idx[np.random.randint(m)]
        d = idx[np.random.randint(m)]
        ux = xyz[b, 0] - xyz[a, 0]
        uy = xyz[b, 1] - xyz[a, 1]
        uz = xyz[b, 2] - xyz[a, 2]
        vx = xyz[d, 0] - xyz[a, 0]
        vy = xyz[d, 1] - xyz[a, 1]
        vz = xyz[d, 2] - xyz[a, 2]
        nx = uy * vz - uz * vy
        ny = uz * vx - ux * vz
        nz = ux * vy - uy * vx
        nn = math.sqrt(nx * nx + ny * ny + nz * nz)
        if nn < 1e-12:
            continue
        nx /= nn
        ny /= nn
        nz /= nn
        if abs(nx * mx + ny * my + nz * mz) < ransac.cos_agree:
            continue
        best = max(best, _inliers(idx, m, xyz, a, nx, ny, nz, ransac.distance))
    return best


@nb.njit(cache=True)
def _plane_check(cells, dirs, hist, xyz, normals, candidates, ransac, out):
    """2D grid: RANSAC plane through each candidate cell's most populous group, checked against its direction."""
    np.random.seed(ransac.seed)
    for c in candidates:
        idx = np.empty(cells.bounds[c + 1] - cells.bounds[c], dtype=np.int64)
        m, mx, my, mz = _top_group(c, cells, dirs, hist.top_bin, hist.turned, normals, idx)
        if m < 3:
            continue
        norm = math.sqrt(mx * mx + my * my + mz * mz)
        mx /= norm
        my /= norm
        mz /= norm
        out[c] = _best_support(idx, m, xyz, mx, my, mz, ransac) >= 0.5 * m


def _histograms(ncell):
    return Histograms(np.zeros(ncell, dtype=np.int64), np.zeros(ncell, dtype=np.int64),
                      np.zeros(ncell, dtype=np.int64), np.zeros(ncell, dtype=np.bool_),
                      np.zeros(ncell, dtype=np.int64), np.zeros(ncell))


def _classify_cells(p, xyz, normals, dirs, rough, rest, flat, ncell):
    """Building, vegetation or other for each cell (flat index ``flat``) from its non-ground points
    ``rest``; returns (classes, checked, scattered: checked with more than D groups)."""
    order, bounds = _counting_order(flat[rest], ncell)
    cells = CellPoints(rest[order], bounds)
    hist = _histograms(ncell)
    _histogram_cells(cells, dirs, np.zeros(len(xyz), np.bool_) if rough is None else rough, p.min_group_points, hist)
    checked = hist.total >= p.min_cell_points
    planar = checked & (hist.top >= p.major * hist.total)
    if p.grid == "2d":
        ok = np.zeros(ncell, dtype=np.bool_)
        ransac = Ransac(p.ground_distance, math.cos(math.radians(p.bin_deg)), p.ransac_iterations, p.seed)
        _plane_check(cells, dirs, hist, xyz, normals, np.flatnonzero(planar), ransac, ok)
        building = planar & ok
    else:
        building = planar
    cls = np.full(ncell, C_NONE, dtype=np.uint8)
    cls[hist.total > 0] = C_OTHER
    scattered = checked & (hist.groups > p.vegetation_groups)
    if rough is None:
        cls[scattered] = C_VEGETATION
    else:
        # many directions on smooth faces is a heap of slabs (rubble), on rough ones foliage
        cls[scattered & (hist.rough >= p.vegetation_rough_fraction)] = C_VEGETATION
        building = building | (scattered & (hist.rough < p.vegetation_rough_fraction))
    if rough is not None and p.canopy_rough_fraction is not None:
        # a canopy seen from above shows one direction at the normals' scale, but its points are rough
        canopy = building & (hist.rough >= p.canopy_rough_fraction)
        building = building & ~canopy
        cls[canopy] = C_VEGETATION
    cls[building] = C_BUILDING
    return cls, checked, scattered

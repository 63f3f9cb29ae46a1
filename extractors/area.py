"""Area classification: every point becomes ground, building, vegetation or other.

The paper's phases, on a 2D grid (B x B columns) or a 3D grid (B x B x H cells):

1. **Ground seed**: normals are grouped in a direction histogram; on the most
   populous group of upward normals a RANSAC plane is searched; the points
   within A of the plane whose normals agree with it (within E) are the seed.
   One change: ground is the lowest surface, so the plane chosen is the best
   supported one with at most 3 % of the points more than A below it (or, if
   every plane cuts the terrain, as on a hillside, the lowest well supported
   one). In an airborne scan of a dense town roofs outnumber the ground, and
   the plain inlier count picks a roof.
2. **Ground growth** (our extension; a single plane fails on hills and
   rubble): the ground grows from the seed over voxels of upward-facing points
   whose mean normals differ by less than E and whose centroids lie within
   ``ground_step`` of each other's tangent plane. Walls, kerbs and rubble
   edges stop it. ``ground_method="plane"`` gives the paper's single plane,
   and ``"surface"`` the lowest smooth surface (see :mod:`extractors.ground`),
   for airborne scans of steep built-up slopes.
3. **Direction histograms** per grid cell (only cells with at least
   ``min_cell_points`` points): a group is one direction bin of about
   ``bin_deg`` degrees; it is dominating above 50 % of the cell's points,
   major from C to 50 %. C is 20 % on the 2D grid and 30 % on the 3D grid.
   - 2D grid: building when a dominating or major group exists and a RANSAC
     plane through that group's points agrees with its direction;
   - 3D grid: building when a dominating or major group exists;
   - otherwise vegetation when there are more than D groups, else other.
4. **Ground extension**: a building cell next to a ground cell becomes ground
   where its normals differ from the neighbouring ground's by less than E.
5. **Correction**: an orphan cell (building, vegetation or other with no
   neighbour of its class) takes the majority class of its neighbours; an
   "other" cell does the same when one class holds most of its neighbours.
   Cells with too few points to be checked take the majority class of their
   checked neighbours, and "other" when they have none.

Normals must be unit vectors; they are used up to sign for ground (a normal
pointing down is flipped) and as given for the direction groups.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from .grid import bounds
from .ground import connected_to, ground_seed, grow_ground, surface_ground
from .params import AreaParams
from .pointcloud import ASPRS_BUILDING, ASPRS_GROUND, ASPRS_OTHER, ASPRS_VEGETATION

# cell classes, in this order on the cell grids
C_NONE, C_GROUND, C_BUILDING, C_VEGETATION, C_OTHER = 0, 1, 2, 3, 4
CELL_TO_ASPRS = np.array([ASPRS_OTHER, ASPRS_GROUND, ASPRS_BUILDING, ASPRS_VEGETATION, ASPRS_OTHER], dtype=np.uint8)


# ---------------------------------------------------------------------------
# Direction histogram bins: bands of polar angle, each split in azimuth so bins have about equal area
# ---------------------------------------------------------------------------

def direction_bins(bin_deg: float, shifted: bool = False) -> tuple[np.ndarray, int]:
    """Bin table (first bin and lower polar edge of each band) and the number of bins.

    Bands of polar angle about ``bin_deg`` wide, each cut in azimuth so bins
    have about equal area. The first and last bands are caps around the
    poles (so a horizontal surface falls in one bin): half a band wide, or,
    ``shifted``, a full band, which moves every band edge by half a band.
    """
    w = math.radians(bin_deg)
    start = w if shifted else w / 2
    inner = max(1, int(round((math.pi - 2 * start) / w)))
    edges = np.r_[0.0, start + np.arange(inner + 1) * (math.pi - 2 * start) / inner, math.pi]
    per = [1] + [max(1, int(round(2 * math.pi * math.sin(0.5 * (edges[b] + edges[b + 1])) / w)))
                 for b in range(1, len(edges) - 2)] + [1]
    first = np.cumsum([0] + per).astype(np.int64)
    return np.ascontiguousarray(np.c_[first, np.r_[edges[:-1], 0.0][: len(first)]]), int(sum(per))


@nb.njit(cache=True)
def _cos_edges(table):
    # band edges as cosines (descending), so no arccos per point
    bands = table.shape[0] - 1
    cos_edge = np.empty(bands + 1)
    for b in range(bands):
        cos_edge[b] = math.cos(table[b, 1])
    cos_edge[bands] = -2.0
    return cos_edge


@nb.njit(cache=True, inline="always")
def _bin_one(z, az, table, cos_edge, azimuth_offset):
    bands = table.shape[0] - 1
    b = 0
    while b < bands - 1 and z <= cos_edge[b + 1]:
        b += 1
    first = np.int64(table[b, 0])
    per = np.int64(table[b + 1, 0]) - first
    if per == 1:
        return first
    return first + int(az / (2 * math.pi) * per + azimuth_offset) % per


@nb.njit(cache=True, parallel=True)
def _bin_of(normals, table, azimuth_offset, out):
    cos_edge = _cos_edges(table)
    for i in nb.prange(normals.shape[0]):
        az = math.atan2(normals[i, 1], normals[i, 0]) + math.pi
        out[i] = _bin_one(normals[i, 2], az, table, cos_edge, azimuth_offset)


@nb.njit(cache=True, parallel=True)
def _bin_pair(normals, table, table2, out, out2):
    cos_edge = _cos_edges(table)
    cos_edge2 = _cos_edges(table2)
    for i in nb.prange(normals.shape[0]):
        az = math.atan2(normals[i, 1], normals[i, 0]) + math.pi
        out[i] = _bin_one(normals[i, 2], az, table, cos_edge, 0.0)
        out2[i] = _bin_one(normals[i, 2], az, table2, cos_edge2, 0.5)


def bin_normals(normals: np.ndarray, bin_deg: float, turned: bool = False) -> tuple[np.ndarray, int]:
    """Direction bin of each unit normal, and the number of bins.

    ``turned`` uses the second binning, whose band edges and azimuth edges
    fall half a bin from the first's: a direction on an edge of one lies
    inside a bin of the other (walls along the axes sit exactly on azimuth
    edges, and a plane split in two bins could miss "major").
    """
    table, nbins = direction_bins(bin_deg, shifted=turned)
    out = np.empty(len(normals), dtype=np.int64)
    _bin_of(np.ascontiguousarray(normals, dtype=np.float64), table, 0.5 if turned else 0.0, out)
    return out, nbins


def bin_normals_both(normals: np.ndarray, bin_deg: float) -> tuple[np.ndarray, np.ndarray, int]:
    """Both binnings of :func:`bin_normals` in one pass (the azimuth once), and the larger bin count."""
    table, nbins = direction_bins(bin_deg)
    table2, nbins2 = direction_bins(bin_deg, shifted=True)
    out = np.empty(len(normals), dtype=np.int64)
    out2 = np.empty(len(normals), dtype=np.int64)
    _bin_pair(np.ascontiguousarray(normals, dtype=np.float64), table, table2, out, out2)
    return out, out2, max(nbins, nbins2)


# ---------------------------------------------------------------------------
# Cell classification
# ---------------------------------------------------------------------------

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
def _histogram_cells(order, bounds, bins, bins2, rough, nbins, min_group, out_total, out_top, out_top_bin,
                     out_turned, out_groups, out_rough):
    """Per cell: points, the largest group over both binnings (its bin and binning) and the group count."""
    ncell = bounds.shape[0] - 1
    for c in nb.prange(ncell):
        total = bounds[c + 1] - bounds[c]
        out_total[c] = total
        if total == 0:
            continue
        h = np.zeros(nbins, dtype=np.int64)
        h2 = np.zeros(nbins, dtype=np.int64)
        nr = 0
        for t in range(bounds[c], bounds[c + 1]):
            h[bins[order[t]]] += 1
            h2[bins2[order[t]]] += 1
            nr += rough[order[t]]
        out_rough[c] = nr / total
        top = 0
        top_bin = -1
        turned = False
        groups = 0
        for b in range(nbins):
            if h[b] >= min_group:
                groups += 1
            if h[b] > top:
                top = h[b]
                top_bin = b
                turned = False
            if h2[b] > top:
                top = h2[b]
                top_bin = b
                turned = True
        out_top[c] = top
        out_top_bin[c] = top_bin
        out_turned[c] = turned
        out_groups[c] = groups


@nb.njit(cache=True)
def _plane_check(order, bounds, bins, bins2, top_bin, turned, xyz, normals, candidates, distance, cos_agree,
                 iterations, seed, out):
    """2D grid: RANSAC plane through each candidate cell's most populous group, checked against its direction."""
    np.random.seed(seed)
    for c in candidates:
        idx = np.empty(bounds[c + 1] - bounds[c], dtype=np.int64)
        m = 0
        mx = my = mz = 0.0
        for t in range(bounds[c], bounds[c + 1]):
            i = order[t]
            if (bins2[i] if turned[c] else bins[i]) == top_bin[c]:
                idx[m] = i
                m += 1
                mx += normals[i, 0]
                my += normals[i, 1]
                mz += normals[i, 2]
        if m < 3:
            continue
        norm = math.sqrt(mx * mx + my * my + mz * mz)
        mx /= norm
        my /= norm
        mz /= norm
        best = 0
        for _ in range(iterations):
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
            if abs(nx * mx + ny * my + nz * mz) < cos_agree:
                continue
            inl = 0
            for t in range(m):
                j = idx[t]
                if abs((xyz[j, 0] - xyz[a, 0]) * nx + (xyz[j, 1] - xyz[a, 1]) * ny
                       + (xyz[j, 2] - xyz[a, 2]) * nz) <= distance:
                    inl += 1
            best = max(best, inl)
        out[c] = best >= 0.5 * m


def _neighbour_offsets(ndim: int) -> np.ndarray:
    r = [-1, 0, 1]
    if ndim == 2:
        return np.array([(a, b, 0) for a in r for b in r if (a, b) != (0, 0)], dtype=np.int64)
    return np.array([(a, b, c) for a in r for b in r for c in r if (a, b, c) != (0, 0, 0)], dtype=np.int64)


@nb.njit(cache=True)
def _correct(cls, checked, offsets, weak_majority):
    """Orphans and weak 'other' cells take their neighbours' majority class; unchecked cells too.

    Also returns which cells have a class from a check or from checked neighbours.
    """
    nx, ny, nz = cls.shape
    out = cls.copy()
    resolved = checked.copy()
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                c = cls[i, j, k]
                if c == C_NONE or c == C_GROUND:
                    continue
                votes = np.zeros(5, dtype=np.int64)
                for o in range(offsets.shape[0]):
                    a = i + offsets[o, 0]
                    b = j + offsets[o, 1]
                    d = k + offsets[o, 2]
                    if 0 <= a < nx and 0 <= b < ny and 0 <= d < nz and checked[a, b, d]:
                        votes[cls[a, b, d]] += 1
                n = votes[C_BUILDING] + votes[C_VEGETATION] + votes[C_OTHER]
                best = C_BUILDING
                for v in (C_VEGETATION, C_OTHER):
                    if votes[v] > votes[best]:
                        best = v
                if n == 0:
                    continue
                if not checked[i, j, k]:
                    out[i, j, k] = best
                    resolved[i, j, k] = True
                elif votes[c] == 0:
                    out[i, j, k] = best                       # orphan
                elif c == C_OTHER and votes[best] > weak_majority * n and best != C_OTHER:
                    out[i, j, k] = best
    return out, resolved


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


@nb.njit(cache=True, parallel=True)
def _upward(normals, out):
    """Normals flipped to point up (z >= 0), in one pass (numpy broadcasts the sign row by row, a
    three-element inner loop per point)."""
    for i in nb.prange(normals.shape[0]):
        s = -1.0 if normals[i, 2] < 0 else 1.0
        out[i, 0] = s * normals[i, 0]
        out[i, 1] = s * normals[i, 1]
        out[i, 2] = s * normals[i, 2]


@nb.njit(cache=True, parallel=True)
def _extend(rest, flat, ext_cells, near_unit, up, cos_e, out):
    """Ground extension: points of the extended cells whose normal agrees with the ground near them."""
    for t in nb.prange(rest.shape[0]):
        i = rest[t]
        c = flat[i]
        if ext_cells[c] and (up[i, 0] * near_unit[c, 0] + up[i, 1] * near_unit[c, 1]
                             + up[i, 2] * near_unit[c, 2]) >= cos_e:
            out[i] = True


@nb.njit(cache=True)
def _sum_by_cell(flat, mask, vec, count, total):
    for i in range(flat.shape[0]):
        if mask[i]:
            c = flat[i]
            count[c] += 1
            total[c, 0] += vec[i, 0]
            total[c, 1] += vec[i, 1]
            total[c, 2] += vec[i, 2]


def _cell_index(xyz, lo, cell, height, hi, factors=(1,)):
    """Flat cell index of each point and the grid shape, for cells ``factors`` times ``cell`` (one row
    and shape each); ``height`` None makes columns (2D grid)."""
    span = np.floor(np.array([(hi[0] - lo[0]) / cell, (hi[1] - lo[1]) / cell,
                              0.0 if height is None else (hi[2] - lo[2]) / height])).astype(np.int64)
    f = np.asarray(factors, dtype=np.int64)
    shapes = span[None, :] // f[:, None] + 1
    if height is None:
        shapes[:, 2] = 1
    if float(np.prod(shapes[0].astype(float))) > 200_000_000:
        raise ValueError(f"area grid of {tuple(shapes[0])} cells is too large; use larger cells")
    flat = np.empty((len(f), len(xyz)), dtype=np.int64)
    _flat_cells(xyz, lo, float(cell), -1.0 if height is None else float(height), shapes, f, flat)
    return flat, shapes


def _classify_cells(p, xyz, normals, bins, bins2, nbins, rough, rest, flat, ncell):
    """Building, vegetation or other for each cell from its non-ground points; (classes, checked)."""
    order, bounds = _counting_order(flat[rest], ncell)
    order = rest[order]
    total = np.zeros(ncell, dtype=np.int64)
    top = np.zeros(ncell, dtype=np.int64)
    top_bin = np.zeros(ncell, dtype=np.int64)
    turned = np.zeros(ncell, dtype=np.bool_)
    groups = np.zeros(ncell, dtype=np.int64)
    rough_frac = np.zeros(ncell)
    _histogram_cells(order, bounds, bins, bins2, np.zeros(len(xyz), np.bool_) if rough is None else rough, nbins,
                     p.min_group_points, total, top, top_bin, turned, groups, rough_frac)
    checked = total >= p.min_cell_points
    planar = checked & (top >= p.major * total)
    if p.grid == "2d":
        ok = np.zeros(ncell, dtype=np.bool_)
        _plane_check(order, bounds, bins, bins2, top_bin, turned, xyz, normals, np.flatnonzero(planar),
                     p.ground_distance, math.cos(math.radians(p.bin_deg)), p.ransac_iterations, p.seed, ok)
        building = planar & ok
    else:
        building = planar
    cls = np.full(ncell, C_NONE, dtype=np.uint8)
    cls[total > 0] = C_OTHER
    scattered = checked & (groups > p.vegetation_groups)
    if rough is None:
        cls[scattered] = C_VEGETATION
    else:
        # many directions on smooth faces is a heap of slabs (rubble), on rough ones foliage
        cls[scattered & (rough_frac >= p.vegetation_rough_fraction)] = C_VEGETATION
        building = building | (scattered & (rough_frac < p.vegetation_rough_fraction))
    cls[building] = C_BUILDING
    return cls, checked, scattered


@dataclass
class AreaResult:
    """Per-point ASPRS codes and what the classification went through."""

    codes: np.ndarray           # (n,) uint8 ASPRS: 2 ground, 6 building, 5 vegetation, 1 other
    seed: np.ndarray            # (n,) bool ground seed
    ground_plane: np.ndarray    # (4,) n, d of the seed plane
    cell_origin: np.ndarray     # (3,)
    cell_size: np.ndarray       # (3,) B, B, H (H = column height on the 2D grid)
    cell_class: np.ndarray      # (nx, ny, nz) uint8 C_* after correction
    stats: dict
    heap: np.ndarray | None = None   # (n,) bool: in a checked cell with more than D direction groups
    rough: np.ndarray | None = None  # (n,) bool: foliage-like neighbourhood (None without planarity or curvature)


def classify_area(xyz: np.ndarray, normals: np.ndarray, params: AreaParams | None = None,
                  curvature: np.ndarray | None = None, planarity: np.ndarray | None = None) -> AreaResult:
    """Classify every point of a cloud with normals into ground, building, vegetation or other.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> ground = np.c_[rng.uniform(0, 20, (20000, 2)), np.zeros(20000)]
    >>> wall = np.c_[np.full(5000, 10.0), rng.uniform(2, 8, 5000), rng.uniform(0.5, 6, 5000)]
    >>> n = np.r_[np.tile([0, 0, 1.0], (20000, 1)), np.tile([1.0, 0, 0], (5000, 1))]
    >>> r = classify_area(np.vstack([ground, wall]), n)
    >>> float((r.codes[:20000] == 2).mean()), float((r.codes[20000:] == 6).mean())
    (1.0, 1.0)
    """
    p = params or AreaParams()
    xyz = np.ascontiguousarray(xyz, dtype=np.float64)
    normals = np.ascontiguousarray(normals, dtype=np.float64)
    n = len(xyz)
    if n == 0:
        raise ValueError("area classification needs a cloud with points")
    if normals.shape != xyz.shape:
        raise ValueError(f"normals shape {normals.shape} does not match points {xyz.shape}")
    up = np.empty_like(normals)
    _upward(normals, up)
    # the seed looks at upward normals only
    steep = up[:, 2] < math.cos(math.radians(p.extension_deg))
    bins, bins2, nbins = bin_normals_both(normals, p.bin_deg)
    # the upward normals' bins differ only where a normal was flipped
    up_bins = bins.copy()
    flipped = np.flatnonzero((normals[:, 2] < 0) & ~steep)
    up_bins[flipped] = bin_normals(up[flipped], p.bin_deg)[0]
    up_bins[steep] = -1
    cos_e = math.cos(math.radians(p.extension_deg))

    seed, pn, pd = ground_seed(xyz, up, up_bins, distance=p.ground_distance, agree_deg=p.extension_deg,
                               iterations=p.ransac_iterations, seed=p.seed)
    if p.ground_method == "growth" and seed.any():
        ground = grow_ground(xyz, up, seed, voxel=p.ground_voxel, link=p.ground_link, step=p.ground_step,
                             agree_deg=p.extension_deg, max_slope_deg=p.ground_max_slope_deg) | seed
    elif p.ground_method == "surface":
        ground = surface_ground(xyz, cell=p.surface_cell, slope=p.surface_slope, window=p.surface_window,
                                threshold=p.surface_threshold, slope_scale=p.surface_slope_scale,
                                phases=p.surface_phases)
        # a roof wider than the window, or cut by the edge of the scan, survives the opening:
        # keep only the surface connected to the seed
        ground = connected_to(xyz, ground, seed, p.ground_link)
    else:
        ground = seed.copy()

    # the grid over all points; ground points are counted apart from the rest
    lo, hi = bounds(xyz)
    height = p.cell_height if p.grid == "3d" else None
    flats, shapes = _cell_index(xyz, lo, p.cell, height, hi, factors=(1, 2, 4))
    flat, shape = flats[0], shapes[0]
    ncell = int(np.prod(shape))
    rest = np.flatnonzero(~ground)
    # rough: foliage-like neighbourhoods; planarity tells leaves from the faces and edges of rubble
    # better than curvature does (rubble edges curve too, but stay planar on one side)
    rough = None
    if planarity is not None:
        rough = np.asarray(planarity) < p.rough_planarity
    elif curvature is not None:
        rough = np.asarray(curvature) > p.rough_curvature
    cls, checked, scattered = _classify_cells(p, xyz, normals, bins, bins2, nbins, rough, rest, flat, ncell)
    # cells too sparse to check, with no checked neighbour either (far from the scanner): the
    # same tests on cells twice and four times as large
    coarse = []
    for cflat, cshape in zip(flats[1:], shapes[1:], strict=True):
        ccls, cchecked, _ = _classify_cells(p, xyz, normals, bins, bins2, nbins, rough, rest, cflat,
                                            int(np.prod(cshape)))
        coarse.append((cflat, np.where(cchecked, ccls, C_NONE)))
    point_cls = np.full(n, C_OTHER, dtype=np.uint8)

    # ground extension: building cells next to ground, where their normals agree with that ground
    gcount = np.zeros(ncell, dtype=np.int64)
    gnorm = np.zeros((ncell, 3))
    _sum_by_cell(flat, ground, up, gcount, gnorm)
    gcount = gcount.reshape(tuple(shape))
    gnorm = gnorm.reshape(tuple(shape) + (3,))
    offsets = _neighbour_offsets(2 if p.grid == "2d" else 3)
    near = np.zeros(tuple(shape) + (3,))
    pad = [(1, 1)] * 3 + [(0, 0)]
    gp = np.pad(gnorm, pad)
    for o in np.vstack([offsets, [[0, 0, 0]]]):
        near += gp[1 + o[0]:1 + o[0] + shape[0], 1 + o[1]:1 + o[1] + shape[1], 1 + o[2]:1 + o[2] + shape[2]]
    nlen = np.linalg.norm(near, axis=-1)
    has_ground = nlen > 0
    near_unit = np.zeros_like(near)
    near_unit[has_ground] = near[has_ground] / nlen[has_ground, None]
    cell_grid = cls.reshape(tuple(shape))
    ext_cells = (cell_grid == C_BUILDING) & has_ground & p.ground_extension
    extended = np.zeros(n, dtype=bool)
    if ext_cells.any():
        _extend(rest, flat, ext_cells.reshape(-1), near_unit.reshape(-1, 3), up, cos_e, extended)

    corrected, resolved = _correct(cell_grid, checked.reshape(tuple(shape)), offsets, 0.5)
    point_cls[rest] = corrected.reshape(-1)[flat[rest]]
    loose = rest[~resolved.reshape(-1)[flat[rest]]]
    for cflat, ccls in coarse:
        take = ccls[cflat[loose]]
        point_cls[loose[take != C_NONE]] = take[take != C_NONE]
        loose = loose[take == C_NONE]
    point_cls[point_cls == C_NONE] = C_OTHER
    point_cls[ground | extended] = C_GROUND
    cell_final = corrected.copy()
    cell_final[(gcount > 0) & (corrected == C_NONE)] = C_GROUND
    codes = CELL_TO_ASPRS[point_cls]
    stats = {
        "seed_points": int(seed.sum()),
        "grown_ground_points": int(ground.sum() - seed.sum()),
        "extended_ground_points": int((extended & ~ground).sum()),
        "cells_checked": int(checked.sum()),
        "cells_building": int((corrected == C_BUILDING).sum()),
        "cells_vegetation": int((corrected == C_VEGETATION).sum()),
        "cells_other": int((corrected == C_OTHER).sum()),
        "corrected_cells": int((corrected != cell_grid).sum()),
    }
    heap = scattered[flat] & ~(ground | extended)
    h = (xyz[:, 2].max() - lo[2]) + 1e-9 if p.grid == "2d" else p.cell_height
    return AreaResult(codes, seed, np.r_[pn, pd], lo, np.array([p.cell, p.cell, h]), cell_final, stats, heap, rough)

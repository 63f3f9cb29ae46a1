"""Area classification: every point becomes ground, building, vegetation or other.

The paper's phases, on a 2D grid (B x B columns) or a 3D grid (B x B x H cells):

1. **Ground seed**: normals are grouped in a direction histogram; on the most
   populous group of upward normals a RANSAC plane is searched; the points
   within A of the plane whose normals agree with it (within E) are the seed.
   One change: a candidate plane is scored by its inliers minus the points
   lying more than A below it, because ground is the lowest surface. In an
   airborne scan of a dense town roofs outnumber the ground, and the plain
   inlier count picks a roof.
2. **Ground growth** (our extension; a single plane fails on hills and
   rubble): the ground grows from the seed over voxels of upward-facing points
   whose mean normals differ by less than E and whose centroids lie within
   ``ground_step`` of each other's tangent plane. Walls, kerbs and rubble
   edges stop it. ``ground_growth=False`` gives the paper's single plane.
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
from dataclasses import asdict, dataclass

import numba as nb
import numpy as np

from .pointcloud import ASPRS_BUILDING, ASPRS_GROUND, ASPRS_OTHER, ASPRS_VEGETATION
from .segment import _link_voxels, _roots, voxelise

# cell classes, in this order on the cell grids
C_NONE, C_GROUND, C_BUILDING, C_VEGETATION, C_OTHER = 0, 1, 2, 3, 4
CELL_TO_ASPRS = np.array([ASPRS_OTHER, ASPRS_GROUND, ASPRS_BUILDING, ASPRS_VEGETATION, ASPRS_OTHER], dtype=np.uint8)


@dataclass(frozen=True)
class AreaParams:
    """Parameters of :func:`classify_area`; A..E are the paper's.

    Attributes
    ----------
    grid : str
        "3d" (B x B x H cells, the paper's choice for its results) or "2d" (B x B columns).
    ground_distance : float
        A: largest distance (m) of a ground seed point from the RANSAC plane.
    cell : float
        B: grid cell edge, m.
    cell_height : float
        H: 3D grid cell height, m.
    major_fraction : float or None
        C: lower bound of a "major" group; None means 0.2 on the 2D grid and 0.3 on the 3D grid.
    vegetation_groups : int
        D: more direction groups than this means vegetation.
    extension_deg : float
        E: normal difference (degrees) for ground seed, growth and extension.
    min_cell_points : int
        Only cells with at least this many points are checked.
    bin_deg : float
        Width of a direction group (histogram bin), degrees.
    min_group_points : int
        A bin counts as a group when it holds at least this many points.
    ransac_iterations : int
        RANSAC planes tried (ground seed, and per cell on the 2D grid).
    ground_growth : bool
        Grow the ground from the seed (see module notes); False: the paper's single plane.
    ground_voxel : float
        Growth: voxel edge, m.
    ground_link : float
        Growth: largest distance between linked voxel centroids, m.
    ground_step : float
        Growth: largest offset of a voxel centroid from its neighbour's tangent plane, m.
    ground_max_slope_deg : float
        Growth: points whose normal is steeper than this are never ground.
    rough_curvature : float
        With curvatures given: a point is rough above this surface variation
        (lambda_min / sum; a plane with 2 mm noise is about 1e-3, leaves 0.03 to 0.2).
    vegetation_rough_fraction : float
        With curvatures given: a cell with more than D groups is vegetation only
        when at least this fraction of its points is rough; otherwise it is a
        heap of planar slabs, i.e. rubble, and building.
    seed : int
        Random seed of the RANSAC searches.
    """

    grid: str = "3d"
    ground_distance: float = 0.3
    cell: float = 2.0
    cell_height: float = 2.0
    major_fraction: float | None = None
    vegetation_groups: int = 10
    extension_deg: float = 15.0
    min_cell_points: int = 100
    bin_deg: float = 15.0
    min_group_points: int = 2
    ransac_iterations: int = 200
    ground_growth: bool = True
    ground_voxel: float = 0.25
    ground_link: float = 0.6
    ground_step: float = 0.15
    ground_max_slope_deg: float = 50.0
    rough_curvature: float = 0.02
    vegetation_rough_fraction: float = 0.35
    seed: int = 0

    def __post_init__(self):
        if self.grid not in ("2d", "3d"):
            raise ValueError(f"grid must be '2d' or '3d', got {self.grid!r}")
        for name in ("ground_distance", "cell", "cell_height", "bin_deg", "ground_voxel", "ground_link"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.major_fraction is not None and not 0 < self.major_fraction <= 0.5:
            raise ValueError(f"major_fraction C must be in (0, 0.5], got {self.major_fraction}")

    @property
    def major(self) -> float:
        if self.major_fraction is not None:
            return self.major_fraction
        return 0.2 if self.grid == "2d" else 0.3

    def to_dict(self) -> dict:
        return {**asdict(self), "major_fraction": self.major}


# ---------------------------------------------------------------------------
# Direction histogram bins: bands of polar angle, each split in azimuth so bins have about equal area
# ---------------------------------------------------------------------------

def direction_bins(bin_deg: float) -> tuple[np.ndarray, int]:
    """(first bin of each polar band, total bins) for bins of about ``bin_deg`` degrees.

    The first and last bands are caps of half the width around the poles, so
    that a horizontal surface falls in one bin.
    """
    w = math.radians(bin_deg)
    inner = max(1, int(round((math.pi - w) / w)))
    edges = np.r_[0.0, w / 2 + np.arange(inner + 1) * (math.pi - w) / inner, math.pi]
    per = [1] + [max(1, int(round(2 * math.pi * math.sin(0.5 * (edges[b] + edges[b + 1])) / w)))
                 for b in range(1, len(edges) - 2)] + [1]
    first = np.cumsum([0] + per).astype(np.int64)
    return np.ascontiguousarray(np.c_[first, np.r_[edges[:-1], 0.0][: len(first)]]), int(sum(per))


# A second binning, turned by half a bin about two axes: a direction on a bin edge of one
# binning lies inside a bin of the other (walls along the axes sit exactly on azimuth edges).
def _turn(half_bin: float) -> np.ndarray:
    c, s = math.cos(half_bin), math.sin(half_bin)
    rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    return rx @ rz


@nb.njit(cache=True, parallel=True)
def _bin_of(normals, table, rot, out):
    bands = table.shape[0] - 1
    for i in nb.prange(normals.shape[0]):
        x = rot[0, 0] * normals[i, 0] + rot[0, 1] * normals[i, 1] + rot[0, 2] * normals[i, 2]
        y = rot[1, 0] * normals[i, 0] + rot[1, 1] * normals[i, 1] + rot[1, 2] * normals[i, 2]
        z = rot[2, 0] * normals[i, 0] + rot[2, 1] * normals[i, 1] + rot[2, 2] * normals[i, 2]
        theta = math.acos(min(max(z, -1.0), 1.0))
        b = 0
        while b < bands - 1 and theta >= table[b + 1, 1]:
            b += 1
        first = np.int64(table[b, 0])
        per = np.int64(table[b + 1, 0]) - first
        az = math.atan2(y, x) + math.pi
        a = min(int(az / (2 * math.pi) * per), per - 1)
        out[i] = first + a


def bin_normals(normals: np.ndarray, bin_deg: float, turned: bool = False) -> tuple[np.ndarray, int]:
    """Direction bin of each normal (and the number of bins); ``turned`` uses the second binning."""
    table, nbins = direction_bins(bin_deg)
    rot = _turn(math.radians(bin_deg) / 2) if turned else np.eye(3)
    out = np.empty(len(normals), dtype=np.int64)
    _bin_of(np.ascontiguousarray(normals, dtype=np.float64), table, rot, out)
    return out, nbins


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
    ids, counts = np.unique(bins[up], return_counts=True)
    group = np.flatnonzero(up & (bins == ids[np.argmax(counts)]))
    rng = np.random.default_rng(seed)
    gsample = xyz[rng.choice(group, min(sample, len(group)), replace=False)]
    allsample = xyz[rng.choice(len(xyz), min(sample, len(xyz)), replace=False)]
    tri = gsample[rng.integers(0, len(gsample), (iterations, 3))]
    n, d, ok = _plane_through(tri)
    ok &= n[:, 2] >= math.cos(math.radians(agree_deg))
    if not ok.any():
        return np.zeros(len(xyz), bool), np.array([0.0, 0.0, 1.0]), 0.0
    n, d = n[ok], d[ok]
    dist_g = gsample @ n.T + d              # (sample, planes)
    inliers = (np.abs(dist_g) <= distance).sum(axis=0)
    below = ((allsample @ n.T + d) < -distance).sum(axis=0) * (len(gsample) / len(allsample))
    best = int(np.argmax(inliers - 2.0 * below))
    nb_, db = n[best], d[best]
    # least-squares refinement on the inliers
    inl = gsample[np.abs(gsample @ nb_ + db) <= distance]
    if len(inl) >= 3:
        c = inl.mean(axis=0)
        w, v = np.linalg.eigh(np.cov((inl - c).T))
        nb_ = v[:, 0] * (1 if v[2, 0] >= 0 else -1)
        db = -float(nb_ @ c)
    mask = (np.abs(xyz @ nb_ + db) <= distance) & (normals @ nb_ >= math.cos(math.radians(agree_deg)))
    return mask, nb_, float(db)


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


def grow_ground(xyz: np.ndarray, up_normals: np.ndarray, seed_mask: np.ndarray, *, voxel: float = 0.25,
                link: float = 0.6, step: float = 0.15, agree_deg: float = 15.0,
                max_slope_deg: float = 50.0) -> np.ndarray:
    """Grow the ground from the seed points over smooth, upward-facing surfaces; returns the ground mask."""
    cand = np.flatnonzero((up_normals[:, 2] >= math.cos(math.radians(max_slope_deg))) | seed_mask)
    out = np.zeros(len(xyz), dtype=bool)
    if len(cand) == 0:
        return out
    order, vkeys, begin, end, dims = voxelise(xyz[cand], voxel)
    pts = np.ascontiguousarray(xyz[cand][order])
    nrm = np.ascontiguousarray(up_normals[cand][order], dtype=np.float64)
    nvox = len(vkeys)
    cv = np.zeros((nvox, 3))
    nv = np.zeros((nvox, 3))
    _voxel_means(pts, nrm, begin, end, cv, nv)
    # voxels up to two apart are visited: the link distance cannot exceed that reach
    reach = min(link, 2 * voxel)
    parent = np.arange(nvox, dtype=np.int64)
    _link_voxels(1, vkeys, dims, begin, end, pts, reach * reach, cv, nv, math.cos(math.radians(agree_deg)),
                 step, parent)
    root = _roots(parent)
    seeded_sorted = seed_mask[cand][order]
    has_seed = np.zeros(nvox, dtype=bool)
    vox_of = np.repeat(np.arange(nvox), end - begin)
    has_seed[root[vox_of[seeded_sorted]]] = True
    ground_sorted = has_seed[root[vox_of]]
    # a point joins only when its own normal agrees with its voxel's (keeps wall feet and bush leaves out)
    agree = np.einsum("ij,ij->i", nrm, nv[vox_of]) >= math.cos(math.radians(agree_deg))
    out[cand[order[ground_sorted & (agree | seeded_sorted)]]] = True
    return out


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


def _cell_index(xyz, lo, cell, height):
    """Flat cell index of each point and the grid shape; ``height`` None makes columns (2D grid)."""
    ijk = np.zeros((len(xyz), 3), dtype=np.int64)
    ijk[:, :2] = np.floor((xyz[:, :2] - lo[:2]) / cell).astype(np.int64)
    if height is not None:
        ijk[:, 2] = np.floor((xyz[:, 2] - lo[2]) / height).astype(np.int64)
    shape = ijk.max(axis=0) + 1
    if float(np.prod(shape.astype(float))) > 200_000_000:
        raise ValueError(f"area grid of {tuple(shape)} cells is too large; use larger cells")
    return (ijk[:, 0] * shape[1] + ijk[:, 1]) * shape[2] + ijk[:, 2], shape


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
    return cls, checked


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


def classify_area(xyz: np.ndarray, normals: np.ndarray, params: AreaParams | None = None,
                  curvature: np.ndarray | None = None) -> AreaResult:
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
    up = normals * np.where(normals[:, 2] < 0, -1.0, 1.0)[:, None]
    up_bins, _ = bin_normals(up, p.bin_deg)
    cos_e = math.cos(math.radians(p.extension_deg))

    seed, pn, pd = ground_seed(xyz, up, up_bins, distance=p.ground_distance, agree_deg=p.extension_deg,
                               iterations=p.ransac_iterations, seed=p.seed)
    if p.ground_growth and seed.any():
        ground = grow_ground(xyz, up, seed, voxel=p.ground_voxel, link=p.ground_link, step=p.ground_step,
                             agree_deg=p.extension_deg, max_slope_deg=p.ground_max_slope_deg) | seed
    else:
        ground = seed.copy()

    # the grid over all points; ground points are counted apart from the rest
    lo = xyz.min(axis=0)
    height = p.cell_height if p.grid == "3d" else None
    flat, shape = _cell_index(xyz, lo, p.cell, height)
    ncell = int(np.prod(shape))
    rest = np.flatnonzero(~ground)
    bins, nbins = bin_normals(normals, p.bin_deg)
    bins2, _ = bin_normals(normals, p.bin_deg, turned=True)
    rough = None if curvature is None else np.asarray(curvature) > p.rough_curvature
    cls, checked = _classify_cells(p, xyz, normals, bins, bins2, nbins, rough, rest, flat, ncell)
    # cells too sparse to check, with no checked neighbour either (far from the scanner): the
    # same tests on cells twice and four times as large
    coarse = []
    for factor in (2, 4):
        cflat, cshape = _cell_index(xyz, lo, p.cell * factor, None if height is None else height * factor)
        ccls, cchecked = _classify_cells(p, xyz, normals, bins, bins2, nbins, rough, rest, cflat,
                                         int(np.prod(cshape)))
        coarse.append((cflat, np.where(cchecked, ccls, C_NONE)))
    point_cls = np.full(n, C_OTHER, dtype=np.uint8)

    # ground extension: building cells next to ground, where their normals agree with that ground
    gcount = np.bincount(flat[ground], minlength=ncell).reshape(tuple(shape))
    gnorm = np.zeros((ncell, 3))
    for a in range(3):
        gnorm[:, a] = np.bincount(flat[ground], weights=up[ground, a], minlength=ncell)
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
    ext_cells = (cell_grid == C_BUILDING) & has_ground
    extended = np.zeros(n, dtype=bool)
    if ext_cells.any():
        pts_ext = rest[ext_cells.reshape(-1)[flat[rest]]]
        g = near_unit.reshape(-1, 3)[flat[pts_ext]]
        extended[pts_ext[np.einsum("ij,ij->i", up[pts_ext], g) >= cos_e]] = True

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
    h = (xyz[:, 2].max() - lo[2]) + 1e-9 if p.grid == "2d" else p.cell_height
    return AreaResult(codes, seed, np.r_[pn, pd], lo, np.array([p.cell, p.cell, h]), cell_final, stats)

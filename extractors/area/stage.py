"""The area classification stage: :func:`classify_area` runs the phases in order.

Ground first (seed and growth, :mod:`extractors.ground`), then the cell
classes of the rest (:mod:`.cells`), on the grid and on cells twice and four
times as large, then the ground extension (:mod:`.extension`) and the
correction (:mod:`.correction`); each point takes its cell's class.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..grid import bounds
from ..ground import connected_to, ground_seed, grow_ground, surface_ground
from ..params import AreaParams
from .cells import C_BUILDING, C_GROUND, C_NONE, C_OTHER, C_VEGETATION, CELL_TO_ASPRS, _cell_index, _classify_cells
from .correction import WEAK_MAJORITY, _coarse_classes, _correct, _neighbour_offsets, _point_classes
from .directions import _upward, bin_normals, bin_normals_both
from .extension import _extend_ground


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


def _directions(normals, p):
    """Upward normals, both binnings of the normals, and the bins of the upward normals the
    ground seed looks at (-1 for those steeper than E)."""
    up = np.empty_like(normals)
    _upward(normals, up)
    steep = up[:, 2] < math.cos(math.radians(p.extension_deg))
    dirs = bin_normals_both(normals, p.bin_deg)
    # the upward normals' bins differ only where a normal was flipped
    up_bins = dirs.bins.copy()
    flipped = np.flatnonzero((normals[:, 2] < 0) & ~steep)
    up_bins[flipped] = bin_normals(up[flipped], p.bin_deg)[0]
    up_bins[steep] = -1
    return up, dirs, up_bins


def _find_ground(xyz, up, up_bins, p):
    """The seed mask, the seed plane (n, d) and the ground mask, by ``p.ground_method``."""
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
    return seed, np.r_[pn, pd], ground


def _rough(curvature, planarity, p, later=None, dim=None):
    """Foliage-like neighbourhoods, or None. Planarity tells leaves from the faces and edges of
    rubble better than curvature does (rubble edges curve too, but stay planar on one side)."""
    r = None
    if planarity is not None and (p.rough_measure == "planarity" or curvature is None):
        r = np.asarray(planarity) < p.rough_planarity
    elif curvature is not None:
        r = np.asarray(curvature) > p.rough_curvature
    if later is not None and p.rough_returns:
        r = later.copy() if r is None else (r | later)
    if dim is not None and p.rough_intensity is not None:
        r = dim.copy() if r is None else (r | dim)
    return r


def dim_points(intensity: np.ndarray | None, fraction: float | None) -> np.ndarray | None:
    """The points among the dimmest ``fraction`` of ``intensity`` (ties kept together).

    Parameters
    ----------
    intensity : (N,) array or None
        Each point's recorded intensity.
    fraction : float or None
        The share of the points, dimmest first (``AreaParams.rough_intensity``).

    Returns
    -------
    dim : (N,) bool array or None
        None without intensities, without a fraction, or when every point has the same intensity.

    Examples
    --------
    >>> dim_points(np.array([5, 1, 9, 1, 7]), 0.4).tolist()
    [False, True, False, True, False]
    """
    if intensity is None or fraction is None:
        return None
    values = np.asarray(intensity, dtype=np.float64)
    if not len(values) or values.min() == values.max():
        return None
    return values <= np.quantile(values, fraction, method="lower")


def _stats(seed, ground, extended, checked, corrected, cell_grid):
    return {
        "seed_points": int(seed.sum()),
        "grown_ground_points": int(ground.sum() - seed.sum()),
        "extended_ground_points": int((extended & ~ground).sum()),
        "cells_checked": int(checked.sum()),
        "cells_building": int((corrected == C_BUILDING).sum()),
        "cells_vegetation": int((corrected == C_VEGETATION).sum()),
        "cells_other": int((corrected == C_OTHER).sum()),
        "corrected_cells": int((corrected != cell_grid).sum()),
    }


def classify_area(xyz: np.ndarray, normals: np.ndarray, params: AreaParams | None = None,
                  curvature: np.ndarray | None = None, planarity: np.ndarray | None = None,
                  later: np.ndarray | None = None, dim: np.ndarray | None = None) -> AreaResult:
    """Classify every point of a cloud with normals into ground, building, vegetation or other.

    Parameters
    ----------
    xyz : (N, 3) float array
        Point coordinates in local metres.
    normals : (N, 3) float array
        Unit normals; their sign matters for the direction groups, not for the ground.
    params : AreaParams, optional
        The grid, A..E and the ground method; the defaults are the paper's.
    curvature : (N,) float array, optional
        Surface variation of each point's neighbourhood; used when ``planarity`` is not given.
    planarity : (N,) float array, optional
        Planarity of each point's neighbourhood. With either, a cell of many direction groups
        is vegetation only when enough of its points are rough, and otherwise rubble (building).
    later, dim : (N,) bool arrays, optional
        Points whose pulse returned again after them, and the dimmest points (:func:`dim_points`):
        rough too, by ``rough_returns`` and ``rough_intensity``.

    Returns
    -------
    result : AreaResult
        ASPRS codes per point (2 ground, 6 building, 5 vegetation, 1 other), the ground seed and
        its plane, the cell grid and its classes, counts of each phase (``stats``), and the
        ``heap`` and ``rough`` masks that :func:`extractors.segment.segment` takes.

    Examples
    --------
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
    up, dirs, up_bins = _directions(normals, p)
    seed, plane, ground = _find_ground(xyz, up, up_bins, p)
    # the grid over all points; ground points are counted apart from the rest
    lo, hi = bounds(xyz)
    flats, shapes = _cell_index(xyz, lo, p.cell, p.cell_height if p.grid == "3d" else None, hi, factors=(1, 2, 4))
    flat, shape = flats[0], tuple(shapes[0])
    rest = np.flatnonzero(~ground)
    rough = _rough(curvature, planarity, p, later, dim)
    cls, checked, scattered = _classify_cells(p, xyz, normals, dirs, rough, rest, flat, int(np.prod(shape)))
    cell_grid = cls.reshape(shape)
    offsets = _neighbour_offsets(2 if p.grid == "2d" else 3)
    extended, gcount = _extend_ground(cell_grid, flat, ground, up, rest, offsets, p,
                                      np.ascontiguousarray(xyz[:, 2]))
    corrected, resolved = _correct(cell_grid, checked.reshape(shape), offsets, WEAK_MAJORITY)
    # cells too sparse to check, with no checked neighbour either (far from the scanner): the
    # same tests on cells twice and four times as large
    coarse = _coarse_classes(p, xyz, normals, dirs, rough, rest, flats[1:], shapes[1:])
    point_cls = _point_classes(n, rest, flat, corrected, resolved, coarse)
    point_cls[ground | extended] = C_GROUND
    cell_final = corrected.copy()
    cell_final[(gcount > 0) & (corrected == C_NONE)] = C_GROUND
    heap = scattered[flat] & ~(ground | extended)
    h = (xyz[:, 2].max() - lo[2]) + 1e-9 if p.grid == "2d" else p.cell_height
    return AreaResult(CELL_TO_ASPRS[point_cls], seed, plane, lo, np.array([p.cell, p.cell, h]), cell_final,
                      _stats(seed, ground, extended, checked, corrected, cell_grid), heap, rough)

"""PCA normals: about the ``max_neighbours`` nearest points within a radius, on a Morton grid.

The grid level is chosen per region so that a cell holds about as many points
as the search needs (:mod:`~extractors.preprocess.levels`), and the search
(:mod:`~extractors.preprocess.search`) is exact: a point whose neighbourhood
may reach past the searched block is searched again at the next coarser
level, down to level 0, whose cells are at least the radius.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..grid import MortonGrid, empty, zeros
from .levels import _cells_to_search, _choose_levels, _point_levels, _searched_cells, _tuned_cell_size, _with_neighbours
from .search import MAX_CANDIDATES, Orientation, Outputs, Settings, _normals_at_level


@dataclass
class Normals:
    """Per-point PCA results of :func:`estimate_normals`, in the input order.

    Attributes
    ----------
    normals : (n, 3) float32 array
        Unit normals, zero where not ``valid``.
    curvature : (n,) float32 array
        ``lambda_min / sum(lambda)`` (the "surface variation").
    planarity : (n,) float32 array
        ``(lambda_mid - lambda_min) / lambda_max``.
    neighbours : (n,) int32 array
        Neighbours used, the point itself included.
    valid : (n,) bool array
        The point has a normal: enough neighbours, not all on a line.
    """

    normals: np.ndarray
    curvature: np.ndarray
    planarity: np.ndarray
    neighbours: np.ndarray
    valid: np.ndarray


def estimate_normals(xyz: np.ndarray, *, radius: float = 0.3, max_neighbours: int = 30,
                     min_neighbours: int = 3, degenerate_ratio: float = 1e-6,
                     origins: np.ndarray | None = None, scanner_index: np.ndarray | None = None,
                     depth: int = 6) -> Normals:
    """PCA normals from about the ``max_neighbours`` nearest points within ``radius``.

    As in Open3D's hybrid search, a point's neighbourhood is its nearest
    points (itself included) closer than ``radius``, about ``max_neighbours``
    of them: the points within the distance that holds that many, estimated
    from the last point searched nearby. The normal is the eigenvector of the
    smallest eigenvalue of their covariance.

    Parameters
    ----------
    xyz : (n, 3) float array
        Point coordinates in metres.
    radius : float, optional
        The largest distance of a neighbour, in metres.
    max_neighbours : int, optional
        Neighbours wanted, the point itself included.
    min_neighbours : int, optional
        A point with fewer neighbours gets no normal.
    degenerate_ratio : float, optional
        A neighbourhood whose middle eigenvalue is at most this fraction of
        the largest (points on a line) gives no normal.
    origins : (s, 3) float array, optional
        Scanner positions, in the frame of ``xyz``: each normal points toward
        its point's scanner. Without them normals point upward (z >= 0).
    scanner_index : (n,) int array, optional
        Each point's row in ``origins`` (all 0 when omitted).
    depth : int, optional
        Grid levels below the coarsest, whose cells are at least ``radius``.

    Returns
    -------
    normals : Normals
        Normals, curvature, planarity, neighbour counts and validity per point.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> plane = np.c_[rng.uniform(0, 1, (500, 2)), np.zeros(500)]
    >>> r = estimate_normals(plane, radius=0.2, max_neighbours=20)
    >>> bool(r.valid.all()), bool((r.normals[:, 2] > 0.999).all())
    (True, True)
    >>> below = estimate_normals(plane, radius=0.2, max_neighbours=20, origins=[[0.5, 0.5, -3]])
    >>> bool((below.normals[:, 2] < -0.999).all())
    True
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    n = len(xyz)
    if n == 0:
        return Normals(np.zeros((0, 3), np.float32), np.zeros(0, np.float32), np.zeros(0, np.float32),
                       np.zeros(0, np.int32), np.zeros(0, bool))
    out = Normals(empty((n, 3), np.float32), empty(n, np.float32), empty(n, np.float32), empty(n, np.int32),
                  empty(n, np.bool_))
    grid = MortonGrid(xyz, _tuned_cell_size(xyz, radius, max_neighbours), depth=depth, local=True,
                      warm=(out.normals, out.curvature, out.planarity, out.neighbours, out.valid))
    orient = _orientation(origins, scanner_index, n, grid.origin)
    settings = Settings(float(radius), int(max_neighbours), int(min_neighbours), float(degenerate_ratio), False, 0,
                        MAX_CANDIDATES)
    _search_levels(grid, Outputs(out.normals, out.curvature, out.planarity, out.neighbours, out.valid), orient,
                   settings)
    return out


def _orientation(origins, scanner_index, n: int, grid_origin: np.ndarray) -> Orientation:
    """The scanner origins (in the grid's frame, like its points) and each point's scanner."""
    use_origins = origins is not None
    o = np.zeros((1, 3)) if origins is None else np.asarray(origins, dtype=np.float64).reshape(-1, 3)
    if scanner_index is None:
        sc = np.zeros(n if use_origins else 1, dtype=np.int64)   # read per point only with origins
    else:
        sc = np.asarray(scanner_index, dtype=np.int64)
        if use_origins and (sc.min() < 0 or sc.max() >= len(o)):
            raise ValueError(f"scanner index out of range 0..{len(o) - 1}")
    return Orientation(o - grid_origin, sc, use_origins)


def _search_levels(grid: MortonGrid, out: Outputs, orient: Orientation, settings: Settings) -> None:
    """Search every point from the level chosen for its level-0 cell, then coarser ones for the
    points not resolved yet, down to level 0, whose blocks reach past the radius."""
    n = grid.n
    lvl0 = grid.level(0)
    level_of_cell0 = np.empty(len(lvl0.cells), dtype=np.int64)
    _choose_levels(lvl0, grid.cell_size, settings.kmax, grid.depth, level_of_cell0)
    # each point starts at the level chosen for its level-0 cell
    point_level = empty(n, np.int8)
    _point_levels(lvl0.begin, lvl0.end, level_of_cell0, point_level)
    # points that start at each level or finer
    at_or_finer = np.cumsum(np.bincount(level_of_cell0, weights=lvl0.end - lvl0.begin,
                                        minlength=grid.depth + 1)[::-1])[::-1].astype(np.int64)
    resolved = zeros(n, np.bool_)
    done = 0
    for level in range(grid.depth, -1, -1):
        if at_or_finer[level] == done:
            continue    # every point that starts here or finer is resolved
        if level == 0:
            lv = lvl0
        else:
            # a fine cell's search block lies in its level-0 cell's block: a search at this level
            # reads the level-0 cells it searches and their neighbours only
            searched = _searched_cells(lvl0.begin, lvl0.end, level_of_cell0, level, resolved)
            lv = grid.level_within(level, np.flatnonzero(_with_neighbours(lvl0, searched)))
        todo = _cells_to_search(lv.begin, lv.end, point_level, level, resolved)
        _normals_at_level(grid.local, lv, todo, resolved, grid.order, point_level, out, orient,
                          settings._replace(final=level == 0, level=level))
        done = int(np.count_nonzero(resolved))

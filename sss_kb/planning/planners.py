"""Paths on a traversability map: the paper's diffusion method, and Dijkstra as the baseline.

Both move between the 8 neighbours of a cell, never cutting the corner of a blocked cell (a diagonal
move needs both cells beside it free), so both see the same connectivity.

- :func:`diffusion_path`: the harmonic potential field of the free cells, as an electric potential
  between the start (held at 1) and the goal (held at 0), with blocked cells and the map's edge as
  walls no flow crosses. It solves Laplace's equation by algebraic multigrid (pyamg), then descends the
  potential from the start. A harmonic function has no local minimum inside the free space, so the
  descent always ends at the goal. This is the method the paper runs on a GPU.
- :func:`shortest_path`: Dijkstra's algorithm (scipy's ``csgraph``) on the same moves, with costs of 1 and
  the square root of 2 cells: the shortest path on the grid, to measure the other against.

Cells are (row, column) pairs; lengths are in cells (multiply by the cell size for metres).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage, sparse
from scipy.sparse import csgraph

_MOVES = [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (-1, 1), (1, -1), (1, 1)]
_SQRT2 = math.sqrt(2.0)


class NoPath(ValueError):
    """There is no path: the message says why."""


def check_ends(free: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> None:
    """NoPath naming the reason when ``start`` or ``goal`` is blocked or they are not connected."""
    for name, (i, j) in (("start", start), ("goal", goal)):
        if not (0 <= i < free.shape[0] and 0 <= j < free.shape[1]):
            raise NoPath(f"the {name} lies off the map")
        if not free[i, j]:
            raise NoPath(f"the {name} lies in a cell the robot cannot enter")
    if not connected(free, start, goal):
        raise NoPath("no traversable cells connect the start and the goal")


def connected(free: np.ndarray, a: tuple[int, int], b: tuple[int, int]) -> bool:
    """Whether moves over ``free`` cells lead from ``a`` to ``b`` (4-connected components: what 8 moves
    without corner cutting reach)."""
    labels, _ = ndimage.label(free)
    return bool(labels[a] == labels[b])


def path_length(path: np.ndarray) -> float:
    """Length of a path of cells, in cells.

    Parameters
    ----------
    path : (k, 2) int array
        Cells, (row, column), each a neighbour of the one before.

    Returns
    -------
    float
        The sum of its steps: 1 along a row or column, the square root of 2 on a diagonal.

    Examples
    --------
    >>> round(path_length(np.array([[0, 0], [1, 1], [1, 2]])), 3)
    2.414
    """
    steps = np.abs(np.diff(np.asarray(path), axis=0))
    return float(np.hypot(steps[:, 0], steps[:, 1]).sum()) if len(steps) else 0.0


def _move_graph(free: np.ndarray) -> sparse.csr_matrix:
    """The moves between free cells as a sparse graph over flat cell indices, weighted by their length."""
    ny, nx = free.shape
    idx = np.arange(ny * nx).reshape(ny, nx)
    pad = np.pad(free, 1)

    def shifted(di, dj):
        return pad[1 + di:1 + di + ny, 1 + dj:1 + dj + nx]

    rows, cols, costs = [], [], []
    for di, dj in _MOVES:
        ok = free & shifted(di, dj)
        if di and dj:   # no corner cutting
            ok &= shifted(di, 0) & shifted(0, dj)
        src = idx[ok]
        rows.append(src)
        cols.append(src + di * nx + dj)
        costs.append(np.full(len(src), _SQRT2 if di and dj else 1.0))
    n = ny * nx
    return sparse.csr_matrix((np.concatenate(costs), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))


def shortest_path(free: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> np.ndarray:
    """The shortest 8-connected path from ``start`` to ``goal`` over ``free`` cells, by Dijkstra.

    Parameters
    ----------
    free : (ny, nx) bool array
        The traversability map.
    start, goal : (int, int)
        Cells, (row, column).

    Returns
    -------
    (k, 2) int array
        The cells from start to goal.

    Examples
    --------
    >>> free = np.ones((5, 5), bool); free[1:4, 2] = False
    >>> p = shortest_path(free, (2, 0), (2, 4))
    >>> p[0].tolist(), p[-1].tolist(), round(path_length(p), 3)
    ([2, 0], [2, 4], 6.828)
    """
    free = np.asarray(free, dtype=bool)
    check_ends(free, start, goal)
    ny, nx = free.shape
    s, g = start[0] * nx + start[1], goal[0] * nx + goal[1]
    _, pred = csgraph.dijkstra(_move_graph(free), indices=s, return_predecessors=True)
    cells = [g]
    while cells[-1] != s:
        cells.append(pred[cells[-1]])
    flat = np.array(cells[::-1])
    return np.c_[flat // nx, flat % nx]


def harmonic_potential(free: np.ndarray, goal: tuple[int, int], start: tuple[int, int], *,
                       tol: float = 1e-12, amg: str = "ruge_stuben") -> np.ndarray:
    """The harmonic potential of the free cells between ``start`` (held at 1) and ``goal`` (held at 0):
    in every other free cell the mean of its free 4-neighbours (Laplace's equation; blocked cells and the
    map's edge are walls no flow crosses), solved by algebraic multigrid (``amg``: pyamg's classical
    "ruge_stuben" or "smoothed_aggregation") with conjugate gradients to the relative residual ``tol``.
    Cells the start cannot reach and blocked cells get NaN."""
    import pyamg

    free = np.asarray(free, dtype=bool)
    labels, _ = ndimage.label(free)
    region = labels == labels[start]
    unknown = region.copy()
    unknown[start] = unknown[goal] = False
    ny, nx = free.shape
    idx = -np.ones((ny, nx), dtype=np.int64)
    n = int(unknown.sum())
    idx[unknown] = np.arange(n)
    phi = np.full((ny, nx), np.nan)
    phi[start], phi[goal] = 1.0, 0.0
    if n == 0:
        return phi
    pad_idx = np.pad(idx, 1, constant_values=-1)
    pad_region = np.pad(region, 1)
    ii, jj = np.nonzero(unknown)
    me = idx[ii, jj]
    degree = np.zeros(n)
    rows, cols, vals = [], [], []
    b = np.zeros(n)
    for di, dj in _MOVES[:4]:
        inside = pad_region[ii + 1 + di, jj + 1 + dj]   # a free neighbour; a wall adds nothing
        degree += inside
        nb = pad_idx[ii + 1 + di, jj + 1 + dj]
        inner = inside & (nb >= 0)
        rows.append(me[inner])
        cols.append(nb[inner])
        vals.append(np.full(int(inner.sum()), -1.0))
        # the start or the goal beside this cell: its held value moves to the right-hand side
        held = inside & (nb < 0)
        b[me[held]] += phi[ii[held] + di, jj[held] + dj]
    a = sparse.csr_matrix((np.concatenate([degree, *vals]),
                           (np.concatenate([np.arange(n), *rows]), np.concatenate([np.arange(n), *cols]))),
                          shape=(n, n))
    # classical AMG by default: on this M-matrix it sets up and converges in about half the time of
    # smoothed aggregation (bench/planning.py)
    if amg == "ruge_stuben":
        solver = pyamg.ruge_stuben_solver(a, max_coarse=500)
    elif amg == "smoothed_aggregation":
        solver = pyamg.smoothed_aggregation_solver(a, symmetry="symmetric", max_coarse=500)
    else:
        raise ValueError(f"unknown multigrid {amg!r}; expected ruge_stuben or smoothed_aggregation")
    phi[unknown] = solver.solve(b, tol=tol, accel="cg", maxiter=1000)
    return phi


def diffusion_path(free: np.ndarray, start: tuple[int, int], goal: tuple[int, int], *,
                   potential: np.ndarray | None = None) -> np.ndarray:
    """A path from ``start`` to ``goal`` down the harmonic potential of the free cells: at each step to the
    neighbour (8-connected, no corner cutting) with the lowest potential.

    Parameters
    ----------
    free : (ny, nx) bool array
        The traversability map.
    start, goal : (int, int)
        Cells, (row, column).
    potential : (ny, nx) float array, optional
        :func:`harmonic_potential` of these ends, when it is at hand.

    Returns
    -------
    (k, 2) int array
        The cells from start to goal.

    Examples
    --------
    >>> free = np.ones((5, 5), bool); free[1:4, 2] = False
    >>> p = diffusion_path(free, (2, 0), (2, 4))
    >>> p[0].tolist(), p[-1].tolist()
    ([2, 0], [2, 4])
    """
    free = np.asarray(free, dtype=bool)
    check_ends(free, start, goal)
    phi = harmonic_potential(free, goal, start) if potential is None else potential
    moves = _move_graph(free)
    values = phi.ravel()
    nx = free.shape[1]
    here, goal_flat = start[0] * nx + start[1], goal[0] * nx + goal[1]
    path = [here]
    while here != goal_flat:
        nbrs = moves.indices[moves.indptr[here]:moves.indptr[here + 1]]
        # the lowest neighbour, not the steepest drop per metre, which favours the axes beside the
        # singular start and leaves along a wall
        best = nbrs[np.argmin(values[nbrs])] if len(nbrs) else None   # free neighbours: all solved
        if best is None or not values[best] < values[here] or len(path) > len(values):
            raise NoPath("the potential is flat to the solver's precision between the start and the goal: "
                         "the way is too long and narrow for the diffusion method; use the shortest-path planner")
        here = best
        path.append(here)
    flat = np.array(path)
    return np.c_[flat // nx, flat % nx]

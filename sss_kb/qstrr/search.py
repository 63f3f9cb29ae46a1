"""Consistency of RCC8 networks with disjunctive labels: backtracking over H8 pieces, and scenarios.

Closure alone does not decide consistency: a network can be algebraically
closed and still have no solution. The search refines, one constraint at a
time, a label outside the tractable subclass H8 to one of its H8 pieces
(:data:`sss_kb.qstrr.calculus.SPLITS`), closes the network from that
constraint, and backtracks when closure empties a relation. When every label
lies in H8 the closed network is consistent (Renz and Nebel), so the search
stops there. The constraint refined next is the non-H8 label with the fewest
pieces, then the fewest base relations; pieces are tried largest first.

A scenario (one base relation per pair) is read off a consistent H8 network
without backtracking: refining any pair to a base relation keeps every label
in H8, so the first base relation whose closure succeeds is part of a
solution.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numba.typed import List

from .calculus import COMPOSE, CONVERSE, IN_H8, SIZE, SPLIT_COUNT, SPLITS, UNIVERSAL
from .closure import _close, propagate


@nb.njit(cache=True)
def _pick(m, in_h8, split_count, size):
    n = m.shape[0]
    deg = np.zeros(n, dtype=np.int64)
    for i in range(n):
        c = 0
        for j in range(n):
            if m[i, j] != UNIVERSAL:
                c += 1
        deg[i] = c
    best_i, best_j, best = -1, -1, 1 << 60
    for i in range(n):
        for j in range(i + 1, n):
            r = m[i, j]
            if not in_h8[r]:
                score = (np.int64(split_count[r]) * 16 + size[r]) * 100000 - deg[i] - deg[j]
                if score < best:
                    best, best_i, best_j = score, i, j
    return best_i, best_j


@nb.njit(cache=True)
def _try(base, i, j, rel, queue, inq, comp, conv):
    m = base.copy()
    m[i, j] = rel
    m[j, i] = conv[rel]
    n = m.shape[0]
    a, b = (i, j) if i < j else (j, i)
    inq[a, b] = 1
    queue[0] = a * n + b
    if propagate(m, queue, inq, 0, 1, comp, conv):
        return m, True
    return m, False


@nb.njit(cache=True)
def _search(m, comp, conv, in_h8, splits, split_count, size, max_nodes):  # in_h8: the labels left unsplit
    """(status, the closed H8 refinement or the input, search nodes visited).

    status: 1 consistent, 0 inconsistent, -1 gave up after ``max_nodes`` nodes (when positive).
    """
    n = m.shape[0]
    if not _close(m, comp, conv):
        return 0, m, 0
    queue = np.empty(max(n * (n - 1) // 2 + 1, 2), dtype=np.int64)
    inq = np.zeros((n, n), dtype=np.uint8)
    frames = List()
    frames.append(m)
    fi = List()
    fj = List()
    fnext = List()
    nodes = 0
    cur = m
    while True:
        i, j = _pick(cur, in_h8, split_count, size)
        if i < 0:
            return 1, cur, nodes
        frames.append(cur)
        fi.append(i)
        fj.append(j)
        fnext.append(0)
        descended = False
        while not descended:
            top = len(fi) - 1
            if top < 0:
                return 0, m, nodes
            base = frames[top + 1]
            r = base[fi[top], fj[top]]
            k = fnext[top]
            if k >= split_count[r]:
                frames.pop()
                fi.pop()
                fj.pop()
                fnext.pop()
                continue
            fnext[top] = k + 1
            nodes += 1
            if max_nodes > 0 and nodes > max_nodes:
                return -1, m, nodes
            cand, ok = _try(base, fi[top], fj[top], splits[r, k], queue, inq, comp, conv)
            if ok:
                cur = cand
                descended = True


@nb.njit(cache=True)
def _scenario(m, comp, conv, size):
    """Refine a closed H8 network to base relations; the pair that could not be refined, if any."""
    n = m.shape[0]
    queue = np.empty(max(n * (n - 1) // 2 + 1, 2), dtype=np.int64)
    inq = np.zeros((n, n), dtype=np.uint8)
    for i in range(n):
        for j in range(i + 1, n):
            r = m[i, j]
            if size[r] == 1:
                continue
            done = False
            for b in range(8):
                if r >> b & 1:
                    cand, ok = _try(m, i, j, np.uint8(1 << b), queue, inq, comp, conv)
                    if ok:
                        m = cand
                        done = True
                        break
            if not done:
                return m, i, j
    return m, -1, -1


def _check(matrix: np.ndarray) -> np.ndarray:
    if matrix.dtype != np.uint8 or matrix.ndim != 2 or matrix.shape[0] != matrix.shape[1]:
        raise ValueError(f"an RCC8 network is a square uint8 matrix, got {matrix.dtype} {matrix.shape}")
    return matrix.copy()


def _base_splits():
    pieces = np.zeros((256, 8), dtype=np.uint8)
    for r in range(256):
        bits = [1 << b for b in range(8) if r >> b & 1]
        pieces[r, :len(bits)] = bits
    return SIZE == 1, pieces, SIZE.copy()


_SPLITTINGS = {"h8": (IN_H8, SPLITS, SPLIT_COUNT), "base": _base_splits()}


def solve(matrix: np.ndarray, *, scenario: bool = False, split: str = "h8",
          max_nodes: int = 0) -> tuple[bool | None, np.ndarray | None, int]:
    """Decide the consistency of an RCC8 network.

    Parameters
    ----------
    matrix : (n, n) uint8 array
        The network (see :mod:`sss_kb.qstrr.closure`); left unchanged.
    scenario : bool, optional
        Return a solution holding one base relation per pair.
    split : {"h8", "base"}, optional
        Split labels into H8 pieces, or into base relations: slower, and relying only
        on closure deciding networks of base relations, it is the cross-check.
    max_nodes : int, optional
        Give up after this many search nodes (when positive).

    Returns
    -------
    consistent : bool or None
        None when the search gave up.
    network : (n, n) uint8 array or None
        The closed H8 refinement the search found, or the scenario; None unless consistent.
    nodes : int
        Search nodes visited.

    Examples
    --------
    >>> from sss_kb.qstrr import calculus as cal
    >>> m = np.full((3, 3), cal.UNIVERSAL, dtype=np.uint8)
    >>> np.fill_diagonal(m, cal.BASE[cal.EQ])
    >>> m[0, 1] = m[1, 0] = cal.BASE[cal.EC]
    >>> m[0, 2], m[2, 0] = cal.BASE[cal.NTPP], cal.BASE[cal.NTPPI]
    >>> ok, found, _ = solve(m, scenario=True)
    >>> ok, cal.relation_names(found[1, 2])
    (True, ['PO'])
    """
    if split not in _SPLITTINGS:
        raise ValueError(f"split must be one of {sorted(_SPLITTINGS)}, got {split!r}")
    m = _check(matrix)
    if (m == 0).any():
        return False, None, 0
    tractable, pieces, count = _SPLITTINGS[split]
    status, refined, nodes = _search(m, COMPOSE, CONVERSE, tractable, pieces, count, SIZE, max_nodes)
    if status < 0:
        return None, None, int(nodes)
    if status == 0:
        return False, None, int(nodes)
    if scenario:
        refined, i, j = _scenario(refined, COMPOSE, CONVERSE, SIZE)
        if i >= 0:
            raise AssertionError(f"no base relation of pair ({i}, {j}) closes an H8 network: calculus tables are wrong")
    return True, refined, int(nodes)

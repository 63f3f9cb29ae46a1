"""Algebraic closure (path consistency) of an RCC8 network, with a queue of revised constraints.

A network of ``n`` regions is an ``(n, n)`` uint8 matrix of relation masks
(:mod:`sss_kb.qstrr.calculus`), with EQ on the diagonal and the converse of
``m[i, j]`` at ``m[j, i]``. Closure refines every ``m[i, k]`` to
``m[i, k] & m[i, j] o m[j, k]`` until nothing changes; it returns False as soon
as a relation becomes empty, which proves the network inconsistent.

The kernel reads only rows ``i`` and ``j`` of the matrix for a revised pair
(``m[k, j]`` is the converse of ``m[j, k]``), so its inner loop runs along
contiguous memory, and it skips the third side of a triangle whenever the
second is universal (any non-empty relation composed with the universal one
is universal).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .calculus import COMPOSE, CONVERSE, UNIVERSAL


@nb.njit(cache=True)
def _push(queue, inq, tail, cap, a, b, n):
    if a > b:
        a, b = b, a
    if inq[a, b] == 0:
        inq[a, b] = 1
        queue[tail] = a * n + b
        tail += 1
        if tail == cap:
            tail = 0
    return tail


@nb.njit(cache=True)
def propagate(m, queue, inq, head, tail, comp, conv):
    """Run the closure from the pairs ``queue[head:tail]`` (a ring buffer); False when a relation empties.

    On False the queue flags are cleared so that ``inq`` can be reused.
    """
    n = m.shape[0]
    cap = queue.shape[0]
    while head != tail:
        p = queue[head]
        head += 1
        if head == cap:
            head = 0
        i = p // n
        j = p - i * n
        inq[i, j] = 0
        rij = m[i, j]
        rji = conv[rij]
        for k in range(n):
            if k == i or k == j:
                continue
            rjk = m[j, k]
            rik = m[i, k]
            if rjk != UNIVERSAL:          # i -> k through j
                t = rik & comp[rij, rjk]
                if t != rik:
                    if t == 0:
                        _clear(queue, inq, head, tail, n)
                        return False
                    tail = _store(m, i, k, t, conv, queue, inq, tail, cap)
                    rik = t
            if rik != UNIVERSAL:          # j -> k through i
                t = rjk & comp[rji, rik]
                if t != rjk:
                    if t == 0:
                        _clear(queue, inq, head, tail, n)
                        return False
                    tail = _store(m, j, k, t, conv, queue, inq, tail, cap)
    return True


@nb.njit(cache=True, inline="always")
def _store(m, a, k, t, conv, queue, inq, tail, cap):
    """Write the refined relation ``t`` of ``a`` to ``k`` (and its converse), and queue the pair."""
    m[a, k] = t
    m[k, a] = conv[t]
    return _push(queue, inq, tail, cap, a, k, m.shape[0])


@nb.njit(cache=True)
def _clear(queue, inq, head, tail, n):
    cap = queue.shape[0]
    while head != tail:
        p = queue[head]
        i = p // n
        inq[i, p - i * n] = 0
        head += 1
        if head == cap:
            head = 0


@nb.njit(cache=True)
def _close(m, comp, conv):
    n = m.shape[0]
    cap = n * (n - 1) // 2 + 1
    queue = np.empty(max(cap, 2), dtype=np.int64)
    inq = np.zeros((n, n), dtype=np.uint8)
    tail = 0
    for i in range(n):
        for j in range(i + 1, n):
            if m[i, j] != UNIVERSAL:
                inq[i, j] = 1
                queue[tail] = i * n + j
                tail += 1
    return propagate(m, queue, inq, 0, tail, comp, conv)


def algebraic_closure(matrix: np.ndarray) -> bool:
    """Refine ``matrix`` in place to its algebraic closure; False when that derives an empty relation.

    Parameters
    ----------
    matrix : (n, n) uint8 array
        The network (see the module notes); refined in place.

    Returns
    -------
    closed : bool
        False proves the network inconsistent; True does not prove it consistent
        unless every label lies in H8 (see :mod:`sss_kb.qstrr.search`).

    Examples
    --------
    >>> from sss_kb.qstrr import calculus as cal
    >>> m = np.full((3, 3), cal.UNIVERSAL, dtype=np.uint8)
    >>> np.fill_diagonal(m, cal.BASE[cal.EQ])
    >>> m[0, 1], m[1, 0] = cal.BASE[cal.NTPP], cal.BASE[cal.NTPPI]
    >>> m[1, 2], m[2, 1] = cal.BASE[cal.TPP], cal.BASE[cal.TPPI]
    >>> algebraic_closure(m), cal.relation_names(m[0, 2])
    (True, ['NTPP'])
    """
    if matrix.dtype != np.uint8 or matrix.ndim != 2 or matrix.shape[0] != matrix.shape[1]:
        raise ValueError(f"an RCC8 network is a square uint8 matrix, got {matrix.dtype} {matrix.shape}")
    if (matrix == 0).any():
        return False
    return bool(_close(matrix, COMPOSE, CONVERSE))

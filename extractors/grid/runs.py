"""Runs of equal keys in a sorted key array: the cells of one grid level and their point ranges."""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True, parallel=True)
def sorted_runs(keys, shift):
    """Start of each run of equal ``keys >> shift`` in a sorted key array (plus the end).

    Runs are counted and written in parallel chunks; a run that crosses a
    chunk's edge counts once.

    Parameters
    ----------
    keys : (n,) int64 array
        Sorted keys.
    shift : int
        Low bits ignored: with Morton keys of fine cells, ``3 k`` gives the
        cells ``2**k`` times coarser.

    Returns
    -------
    cells : (m,) int64 array
        The distinct values of ``keys >> shift``, in order.
    starts : (m + 1,) int64 array
        Where each run starts in ``keys``, then ``n``.

    Examples
    --------
    >>> import numpy as np
    >>> cells, starts = sorted_runs(np.array([0, 1, 8, 9, 9, 17]), 3)
    >>> cells.tolist(), starts.tolist()
    ([0, 1, 2], [0, 2, 5, 6])
    """
    n = keys.shape[0]
    nchunk = max(1, min(64, n // 4096))
    step = (n + nchunk - 1) // nchunk
    per = np.zeros(nchunk + 1, dtype=np.int64)
    for ch in nb.prange(nchunk):
        a = ch * step
        b = min(n, a + step)
        count = np.int64(a == 0 and b > 0)     # the first key starts a run
        for i in range(max(a, 1), b):
            count += (keys[i] >> shift) != (keys[i - 1] >> shift)
        per[ch + 1] = count
    off = np.cumsum(per)
    count = off[nchunk]
    starts = np.empty(count + 1, dtype=np.int64)
    cells = np.empty(count, dtype=np.int64)
    for ch in nb.prange(nchunk):
        a = ch * step
        b = min(n, a + step)
        r = off[ch]
        if a == 0 and b > 0:
            starts[0] = 0
            cells[0] = keys[0] >> shift
            r = 1
        prev = keys[max(a, 1) - 1] >> shift if b > a else 0
        for i in range(max(a, 1), b):
            cur = keys[i] >> shift
            if cur != prev:     # the previous key stays in a register: no second load of keys[i - 1]
                starts[r] = i
                cells[r] = cur
                r += 1
            prev = cur
    starts[count] = n
    return cells, starts


@nb.njit(cache=True, parallel=True)
def _runs_within(keys, shift, starts0, chosen):
    """Runs of equal ``keys >> shift`` inside the chosen level-0 cells (begin, end per run)."""
    m = chosen.shape[0]
    per = np.zeros(m + 1, dtype=np.int64)
    for t in nb.prange(m):
        c = chosen[t]
        a = starts0[c]
        b = starts0[c + 1]
        n = 1 if b > a else 0
        for i in range(a + 1, b):
            n += (keys[i] >> shift) != (keys[i - 1] >> shift)
        per[t + 1] = n
    off = np.cumsum(per)
    total = off[m]
    cells = np.empty(total, dtype=np.int64)
    begin = np.empty(total, dtype=np.int64)
    end = np.empty(total, dtype=np.int64)
    for t in nb.prange(m):
        c = chosen[t]
        a = starts0[c]
        b = starts0[c + 1]
        r = off[t]
        if b > a:
            cells[r] = keys[a] >> shift
            begin[r] = a
            prev = keys[a] >> shift
            for i in range(a + 1, b):
                cur = keys[i] >> shift
                if cur != prev:
                    end[r] = i
                    r += 1
                    cells[r] = cur
                    begin[r] = i
                prev = cur
            end[r] = b
    return cells, begin, end

"""Pieces of one object brought together: boxes close to each other, and small fragments.

Far from the scanner a surface breaks into pieces farther apart than F: the
seed growth alone would make each one an object. Pieces of one class whose
boxes come within ``merge_gap`` across and ``merge_gap_z`` vertically are
merged, and a fragment too small to be an object joins the nearest segment
of its class within ``fragment_reach``.
"""

from __future__ import annotations

import numba as nb

from .grow import _union


@nb.njit(cache=True)
def _merge_boxes(order, bmin, bmax, cls, gap, gap_z, parent):
    """Union the boxes of one class within ``gap`` across and ``gap_z`` vertically (sweep along x)."""
    m = order.shape[0]
    for t in range(m):
        a = order[t]
        for u in range(t + 1, m):
            b = order[u]
            if bmin[b, 0] > bmax[a, 0] + gap:
                break
            if (cls[a] == cls[b] and bmin[b, 1] <= bmax[a, 1] + gap and bmin[a, 1] <= bmax[b, 1] + gap
                    and bmin[b, 2] <= bmax[a, 2] + gap_z and bmin[a, 2] <= bmax[b, 2] + gap_z):
                _union(parent, a, b)


@nb.njit(cache=True)
def _attach_fragments(big, small, bmin, bmax, cls, reach, root):
    """Each segment flagged ``small`` joins the nearest segment of ``big`` (sorted by box start
    along x) of its class whose box comes within ``reach`` on every axis."""
    for a in range(small.shape[0]):
        if not small[a]:
            continue
        best = reach
        pick = -1
        for u in range(big.shape[0]):
            b = big[u]
            if bmin[b, 0] > bmax[a, 0] + reach:
                break
            if cls[b] != cls[a]:
                continue
            g = 0.0
            for k in range(3):
                g = max(g, bmin[b, k] - bmax[a, k], bmin[a, k] - bmax[b, k])
            if g <= best:
                best = g
                pick = b
        if pick >= 0:
            root[a] = pick

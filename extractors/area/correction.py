"""Correction: orphan and weak cells take their neighbours' class; sparse cells take a coarser grid's.

The paper's phase 5. An orphan cell (building, vegetation or other with no
neighbour of its class) takes the majority class of its neighbours; an
"other" cell does the same when one class holds most of its neighbours.
Cells with too few points to be checked take the majority class of their
checked neighbours. Those with no checked neighbour either (far from the
scanner) take the class of the checked cell twice, then four times as
large that holds them, and "other" when there is none.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .cells import C_BUILDING, C_GROUND, C_NONE, C_OTHER, C_VEGETATION, _classify_cells

# an "other" cell takes the class that holds more than this share of its checked neighbours
WEAK_MAJORITY = 0.5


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


def _coarse_classes(p, xyz, normals, dirs, rough, rest, flats, shapes):
    """Per coarser grid: the flat cell index of each point and the class of each checked cell
    (C_NONE for the unchecked)."""
    out = []
    for cflat, cshape in zip(flats, shapes, strict=True):
        ccls, cchecked, _ = _classify_cells(p, xyz, normals, dirs, rough, rest, cflat, int(np.prod(cshape)))
        out.append((cflat, np.where(cchecked, ccls, C_NONE)))
    return out


def _point_classes(n, rest, flat, corrected, resolved, coarse):
    """Class of each point that is not ground: its cell's after correction; in a cell left without
    a class, the first coarser cell's that has one; else "other"."""
    point_cls = np.full(n, C_OTHER, dtype=np.uint8)
    point_cls[rest] = corrected.reshape(-1)[flat[rest]]
    loose = rest[~resolved.reshape(-1)[flat[rest]]]
    for cflat, ccls in coarse:
        take = ccls[cflat[loose]]
        point_cls[loose[take != C_NONE]] = take[take != C_NONE]
        loose = loose[take == C_NONE]
    point_cls[point_cls == C_NONE] = C_OTHER
    return point_cls

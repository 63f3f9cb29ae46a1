"""RCC8 relations from geometry: axis-aligned boxes (2D or 3D) and sets of occupied voxels.

Relations are numbered as in :data:`sss_kb.qstrr.relations.NAMES`:
DC=0, EC=1, PO=2, EQ=3, TPP=4, TPPi=5, NTPP=6, NTPPi=7.

Boxes are closed regions. The relation of two boxes depends only on how
their bounds are ordered along each axis, so :func:`box_relations` first
snaps the bounds along each axis into groups: values chained by gaps of at
most ``eps`` become one value. Bounds within ``eps`` of each other are then
equal, so boxes that touch within ``eps`` are EC and boxes equal within
``eps`` are EQ, and the relations are those of exact boxes: a network
computed from geometry is always consistent. (Comparing every pair with a
tolerance instead would not be: A EQ B and B EQ C within eps, A PO C at 2 eps.)

Degenerate boxes. A box with no extent along an axis (a wall of zero
thickness, a cable, or a box whose two bounds fall in one group) is read as a
thin slab straddling its plane, a quarter of the gap to the neighbouring
bound values on either side: RCC8 regions are regular, so a flat box is
taken for the slab it stands for, not for a region with an empty interior.
So a zero-thickness wall inside a room is its proper part, and a wall on a
room's face partially overlaps the room.
"""

from __future__ import annotations

import numpy as np

from .relations import DC, EC, EQ, NTPP, NTPPI, PO, TPP, TPPI


def _check_boxes(mins, maxs) -> tuple[np.ndarray, np.ndarray]:
    mins = np.asarray(mins, dtype=float)
    maxs = np.asarray(maxs, dtype=float)
    if mins.ndim == 2 and mins.shape[0] == 0:
        mins = mins.reshape(0, mins.shape[1] or 3)
        maxs = maxs.reshape(mins.shape)
    if mins.shape != maxs.shape or mins.ndim != 2 or mins.shape[1] not in (2, 3):
        raise ValueError(f"boxes must be (n, 2) or (n, 3) arrays of minima and maxima, "
                         f"got {mins.shape} and {maxs.shape}")
    if not (np.isfinite(mins).all() and np.isfinite(maxs).all()):
        raise ValueError("box coordinates must be finite (found NaN or infinity)")
    if (maxs < mins).any():
        bad = int(np.argmax((maxs < mins).any(axis=1)))
        raise ValueError(f"box {bad} has a maximum below its minimum: {mins[bad]} .. {maxs[bad]}")
    return mins, maxs


def snap_bounds(mins, maxs, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """Bounds as exact integer ranks per axis (order kept, values within eps merged, flat boxes widened).

    Ranks are multiples of 4; a flat box spans its rank +- 1.
    """
    if not eps >= 0:
        raise ValueError(f"eps must be a non-negative length, got {eps}")
    mins, maxs = _check_boxes(mins, maxs)
    n, d = mins.shape
    lo = np.empty((n, d), dtype=np.int64)
    hi = np.empty((n, d), dtype=np.int64)
    for axis in range(d):
        values = np.concatenate([mins[:, axis], maxs[:, axis]])
        order = np.argsort(values, kind="stable")
        gaps = np.diff(values[order]) > eps
        group = np.concatenate([[0], np.cumsum(gaps)]) if len(values) else np.zeros(0, dtype=np.int64)
        rank = np.empty(len(values), dtype=np.int64)
        rank[order] = group * 4
        lo[:, axis], hi[:, axis] = rank[:n], rank[n:]
    flat = lo == hi
    lo[flat] -= 1
    hi[flat] += 1
    return lo, hi


def box_pair_relations(a_min, a_max, b_min, b_max, eps: float = 1e-6) -> np.ndarray:
    """RCC8 relation of each box A[k] to box B[k], comparing bounds pair by pair within eps.

    Use :func:`box_relations` for a set of boxes: its relations are consistent with each other.

    Parameters
    ----------
    a_min, a_max : (n, d) arrays, d = 2 or 3
        Minima and maxima of the boxes A.
    b_min, b_max : (n, d) arrays
        Minima and maxima of the boxes B.
    eps : float, optional
        Tolerance in the boxes' unit (metres): bounds within eps are equal.

    Returns
    -------
    rel : (n,) uint8 array
        The base relation of A[k] to B[k], numbered as in :data:`~sss_kb.qstrr.relations.NAMES`.

    Examples
    --------
    >>> from sss_kb.qstrr.relations import NAMES
    >>> rel = box_pair_relations([[0, 0], [0, 0], [0, 0]], [[2, 2], [1, 1], [1, 1]],
    ...                          [[1, 0], [0, 0], [1, 0]], [[3, 2], [2, 2], [2, 1]])
    >>> [NAMES[r] for r in rel]
    ['PO', 'TPP', 'EC']
    """
    a_min, a_max, b_min, b_max = (np.asarray(v, dtype=float) for v in (a_min, a_max, b_min, b_max))
    separated = ((a_max < b_min - eps) | (b_max < a_min - eps)).any(axis=1)
    overlap = np.minimum(a_max, b_max) - np.maximum(a_min, b_min)
    touching = (overlap <= eps).any(axis=1) & ~separated
    same_min = np.abs(a_min - b_min) <= eps
    same_max = np.abs(a_max - b_max) <= eps
    equal = (same_min & same_max).all(axis=1)
    a_in_b = ((a_min >= b_min - eps) & (a_max <= b_max + eps)).all(axis=1)
    b_in_a = ((b_min >= a_min - eps) & (b_max <= a_max + eps)).all(axis=1)
    tangent = (same_min | same_max).any(axis=1)
    rel = np.full(len(a_min), PO, dtype=np.uint8)
    rel[b_in_a] = np.where(tangent[b_in_a], TPPI, NTPPI)
    rel[a_in_b] = np.where(tangent[a_in_b], TPP, NTPP)
    rel[equal] = EQ
    rel[touching] = EC
    rel[separated] = DC
    return rel


def footprints_meeting(lo: np.ndarray, hi: np.ndarray, lo2: np.ndarray, hi2: np.ndarray):
    """The pairs (k, l) whose footprints meet, touching included: the k-th box of the first set, the l-th
    of the second (x and y of the corners; other columns are ignored).

    An R-tree (shapely's STRtree) on the second set; a box's envelope is the box, so the tree's query is
    exact here. A sweep along one axis alone would compare every box of a column of a city's blocks with
    every other.

    >>> lo, hi = np.array([[0.0, 0], [5, 0]]), np.array([[1.0, 1], [6, 1]])
    >>> [p.tolist() for p in footprints_meeting(lo, hi, np.array([[1.0, 0]]), np.array([[2.0, 1]]))]
    [[0], [0]]
    """
    import shapely

    tree = shapely.STRtree(shapely.box(lo2[:, 0], lo2[:, 1], hi2[:, 0], hi2[:, 1]))
    k, m = tree.query(shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]))
    return k.astype(np.int64), m.astype(np.int64)


def _candidate_pairs(lo: np.ndarray, hi: np.ndarray):
    """Pairs i < j whose closed boxes meet: footprints from the R-tree, then the other axes compared."""
    i, j = footprints_meeting(lo, hi, lo, hi)
    keep = i < j
    i, j = i[keep], j[keep]
    meet = ((lo[i] <= hi[j]) & (lo[j] <= hi[i])).all(axis=1)
    return i[meet], j[meet]


def box_relations(mins, maxs, *, eps: float = 1e-6):
    """RCC8 relations between every pair of boxes that are not DC.

    Parameters
    ----------
    mins, maxs : (n, d) arrays, d = 2 or 3
        Box minima and maxima.
    eps : float
        Tolerance in the boxes' unit (metres): bounds within eps (or chained by
        gaps of at most eps) are equal, so touching within eps is EC and equal
        within eps is EQ.

    Returns
    -------
    i, j, rel : arrays
        For each pair i < j that is not DC, the relation of box i to box j,
        sorted by (i, j). DC is implied for every pair not returned.

    Examples
    --------
    >>> i, j, r = box_relations([[0, 0], [1, 0]], [[1, 1], [2, 1]])
    >>> [(int(a), int(b), int(c)) for a, b, c in zip(i, j, r)]
    [(0, 1, 1)]
    """
    lo, hi = snap_bounds(mins, maxs, eps)
    i, j = _candidate_pairs(lo, hi)
    rel = box_pair_relations(lo[i], hi[i], lo[j], hi[j], eps=0.0)
    keep = rel != DC
    i, j, rel = i[keep], j[keep], rel[keep]
    order = np.lexsort((j, i))
    return i[order], j[order], rel[order]


def voxelise(points, resolution: float, origin=None) -> np.ndarray:
    """The occupied voxels of a point set: unique (k, 3) integer cells of edge ``resolution``.

    Parameters
    ----------
    points : (n, 3) float array
        Point coordinates in metres.
    resolution : float
        The voxels' edge length in metres.
    origin : (3,) float array, optional
        The lowest corner of voxel ``(0, 0, 0)``; the world origin when None. Give the same origin
        to the points of different objects so that their voxels line up.

    Returns
    -------
    voxels : (k, 3) int64 array
        The occupied voxels' integer indices, unique and sorted.

    Examples
    --------
    >>> voxelise([[0.1, 0.1, 0.1], [0.2, 0.3, 0.1], [0.6, 0.1, 0.1]], 0.5)
    array([[0, 0, 0],
           [1, 0, 0]])
    >>> voxelise([[0.1, 0.1, 0.1]], 0.5, origin=[0.2, 0.0, 0.0])
    array([[-1, 0, 0]])
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must be an (n, 3) array, got {p.shape}")
    if not np.isfinite(p).all():
        raise ValueError("point coordinates must be finite (found NaN or infinity)")
    if not resolution > 0:
        raise ValueError(f"voxel resolution must be a positive length, got {resolution}")
    o = np.zeros(3) if origin is None else np.asarray(origin, dtype=float)
    return np.unique(np.floor((p - o) / resolution).astype(np.int64), axis=0)


_OFFSETS = np.stack(np.meshgrid(*[np.arange(-1, 2)] * 3, indexing="ij"), -1).reshape(-1, 3)


def _keys(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=np.int64) + (1 << 20)
    if (v < 0).any() or (v >= 1 << 21).any():
        raise ValueError("voxel indices must lie within +-2^20 of the grid origin")
    return np.unique((v[:, 0] << 42) | (v[:, 1] << 21) | v[:, 2])


def _dilate(v: np.ndarray) -> np.ndarray:
    """The voxels sharing a point (face, edge or corner) with ``v``, ``v`` included."""
    return np.unique((v[:, None, :] + _OFFSETS[None]).reshape(-1, 3), axis=0)


def voxel_relation(a, b) -> int:
    """RCC8 relation of the region made of voxels ``a`` to that of voxels ``b`` (closed unit cubes).

    Interiors meet exactly when the sets share a voxel; the regions connect when
    a voxel of one shares a point with a voxel of the other; a part is
    tangential when one of its voxels shares a point with a voxel outside the whole.

    Parameters
    ----------
    a, b : (k, 3) int arrays
        The voxels of each region (as :func:`voxelise` gives them); at least one each.

    Returns
    -------
    rel : int
        The base relation of a to b, numbered as in :data:`~sss_kb.qstrr.relations.NAMES`.

    Examples
    --------
    >>> from sss_kb.qstrr.relations import NAMES
    >>> NAMES[voxel_relation([[0, 0, 0]], [[1, 1, 1]])], NAMES[voxel_relation([[0, 0, 0]], [[2, 0, 0]])]
    ('EC', 'DC')
    >>> NAMES[voxel_relation([[0, 0, 0]], [[0, 0, 0], [1, 0, 0]])]
    'TPP'
    """
    a = np.asarray(a, dtype=np.int64).reshape(-1, 3)
    b = np.asarray(b, dtype=np.int64).reshape(-1, 3)
    if len(a) == 0 or len(b) == 0:
        raise ValueError("an RCC8 region needs at least one voxel")
    ka, kb = _keys(a), _keys(b)
    shared = np.intersect1d(ka, kb, assume_unique=True)
    if len(shared) == 0:
        return EC if np.isin(_keys(_dilate(a)), kb, assume_unique=True).any() else DC
    a_in_b = len(shared) == len(ka)
    b_in_a = len(shared) == len(kb)
    if a_in_b and b_in_a:
        return EQ
    if a_in_b:
        return TPP if not np.isin(_keys(_dilate(a)), kb, assume_unique=True).all() else NTPP
    if b_in_a:
        return TPPI if not np.isin(_keys(_dilate(b)), ka, assume_unique=True).all() else NTPPI
    return PO


def voxel_relations(voxel_sets):
    """RCC8 relations between every pair of voxel regions that are not DC, as ``(i, j, rel)`` arrays.

    Only pairs whose voxel boxes meet are compared voxel by voxel.

    Parameters
    ----------
    voxel_sets : sequence of (k, 3) int arrays
        The voxels of each region (as :func:`voxelise` gives them); at least one per region.

    Returns
    -------
    i, j, rel : arrays
        For each pair of regions i < j that is not DC, the relation of region i to region j
        (numbered as in :data:`~sss_kb.qstrr.relations.NAMES`), sorted by (i, j).

    Examples
    --------
    >>> from sss_kb.qstrr.relations import NAMES
    >>> room = [[x, y, z] for x in range(3) for y in range(3) for z in range(3)]
    >>> i, j, r = voxel_relations([room, [[1, 1, 1]], [[3, 0, 0]], [[9, 9, 9]]])
    >>> [(int(a), int(b), NAMES[c]) for a, b, c in zip(i, j, r)]
    [(0, 1, 'NTPPi'), (0, 2, 'EC')]
    """
    sets = [np.asarray(v, dtype=np.int64).reshape(-1, 3) for v in voxel_sets]
    if any(len(v) == 0 for v in sets):
        raise ValueError("an RCC8 region needs at least one voxel")
    if not sets:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.uint8)
    lo = np.array([v.min(0) for v in sets], dtype=float)
    hi = np.array([v.max(0) + 1 for v in sets], dtype=float)
    ci, cj = _candidate_pairs(lo, hi)
    out = [(int(i), int(j), voxel_relation(sets[i], sets[j])) for i, j in zip(ci, cj, strict=True)]
    out = sorted(t for t in out if t[2] != DC)
    if not out:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.uint8)
    i, j, r = map(np.array, zip(*out, strict=True))
    return i.astype(np.int64), j.astype(np.int64), r.astype(np.uint8)

"""The segmentation stage: seed growth per class, then the steps that make pieces into objects.

1. **Seed growth** (the paper's, exact, distance F; :mod:`.grow`): each
   class is cut into pieces, its connected components.
2. **Merging** (:mod:`.merge`): pieces of one class whose boxes come within
   ``merge_gap`` across and ``merge_gap_z`` vertically are one segment.
3. **Wall joining** (:mod:`.walls`): wall pieces join the building pieces
   they meet across openings, and, with the scanner origins, across gaps
   that no scanner could see.
4. **Heaps** (:mod:`.heaps`, with ``heap`` and ``rough`` per point from the
   area classification): heaps settle on one class, and poles standing in
   rubble are split off.
5. **Shape check** (:mod:`.shapes`): narrow pillars become trunks or poles,
   low small blocks and cables become other.
6. **Fragments** (:mod:`.merge`): segments below ``min_points`` join the
   nearest segment of their class within ``fragment_reach``; those left
   alone are dropped from the result (their points keep their class).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from ..params import SegmentParams
from ..pointcloud import AREA_CODES
from .grow import _roots, point_components
from .heaps import _settle_heaps, _split_off, _standing_in_rubble
from .measure import COUNT, HEAP, ROUGH, _group, _measure, _piece_stats, _regroup
from .merge import _attach_fragments, _merge_boxes
from .shapes import _check_shapes
from .walls import Layout, _join_walls


@dataclass
class Segments:
    """Segmentation result: per-point object ids and per-object arrays (local metres)."""

    labels: np.ndarray       # (n,) int64 object id, -1 for points in segments below min_points
    area_class: np.ndarray   # (m,) ASPRS code per object
    count: np.ndarray        # (m,)
    bbox_min: np.ndarray     # (m, 3)
    bbox_max: np.ndarray     # (m, 3)
    centroid: np.ndarray     # (m, 3)
    obb_centre: np.ndarray   # (m, 3)
    obb_half: np.ndarray     # (m, 3) half extents along (major, minor, z)
    obb_yaw: np.ndarray      # (m,) radians
    codes: np.ndarray        # (n,) ASPRS code per point after the shape check

    def __len__(self) -> int:
        return len(self.count)


@dataclass
class _Grouping:
    """Pieces (point -> piece ``raw``) grouped into segments (piece -> segment ``seg``).

    The pieces are measured once (boxes, raised boxes and summed moments, see
    :func:`~.measure._piece_stats`); a segment's boxes and sums are those of its pieces.
    The centroids and oriented boxes are ``fresh`` when they are those of the current segments.
    """

    xyz: np.ndarray
    raw: np.ndarray
    seg: np.ndarray
    cls: np.ndarray
    m: int
    pieces: tuple          # bmin, bmax, rmin, rmax, sums of the pieces (None once poles are split off)
    # per segment: box, summed moments (columns of measure.py) and points
    bmin: np.ndarray = None
    bmax: np.ndarray = None
    sums: np.ndarray = None
    count: np.ndarray = None
    # per segment, from the points: centroid and oriented box
    centroid: np.ndarray = None
    obb_c: np.ndarray = None
    obb_h: np.ndarray = None
    yaw: np.ndarray = None
    fresh: bool = False

    def group(self):
        """The segments' boxes, sums and counts from their pieces'."""
        bmin0, bmax0, _, _, sums0 = self.pieces
        self.bmin, self.bmax, self.sums = _group(self.seg, self.m, bmin0, bmax0, sums0)
        self.count = self.sums[:, COUNT].astype(np.int64)
        self.fresh = False

    def regroup(self, root):
        """Merge the segments into their roots (``root``: segment -> root segment)."""
        self.seg, self.cls, self.m = _regroup(self.seg, root, self.cls)
        self.group()

    def measure(self):
        """Centroids and oriented boxes of the current segments."""
        self.centroid, self.count, self.obb_c, self.obb_h, self.yaw = _measure(
            self.xyz, self.raw, self.seg, self.m, self.bmin, self.bmax, self.sums)
        self.fresh = True

    def points_of(self, k):
        """The points of segment ``k``."""
        return self.xyz[np.isin(self.raw, np.flatnonzero(self.seg == k))]


def _grow(xyz, codes, heap, rough, p):
    """Seed growth class by class: the pieces, measured, each its own segment."""
    raw = np.full(len(xyz), -1, dtype=np.int64)
    nxt = 0
    for code in sorted(AREA_CODES.values()):
        idx = np.flatnonzero(codes == code)
        if len(idx) == 0:
            continue
        lab = point_components(xyz[idx], p.distance)
        raw[idx] = lab + nxt
        nxt += int(lab.max()) + 1
    has = raw >= 0
    cls = np.zeros(nxt, dtype=np.uint8)
    cls[raw[has]] = codes[has]
    pieces = _piece_stats(xyz, raw, codes, nxt, heap, rough, p)
    return _Grouping(xyz, raw, np.arange(nxt, dtype=np.int64), cls, nxt, pieces)


def _merge_close(g, p):
    """Merge the segments of one class whose raised boxes come close."""
    _, _, rmin0, rmax0, _ = g.pieces
    parent = np.arange(g.m, dtype=np.int64)
    _merge_boxes(np.argsort(rmin0[:, 0], kind="stable"), rmin0, rmax0, g.cls.astype(np.int64),
                 float(p.merge_gap), float(max(p.merge_gap, p.merge_gap_z)), parent)
    g.regroup(_roots(parent))


def _join_wall_pieces(g, origins, p):
    """Join building segments along their walls (the oriented boxes must be fresh)."""
    _, _, rmin0, rmax0, sums0 = g.pieces
    rmin, rmax, _ = _group(g.seg, g.m, rmin0, rmax0, sums0[:, :0])
    lay = Layout(g.cls, rmin, rmax, g.obb_c, g.obb_h, g.yaw, g.count)
    merged = _join_walls(lay, p, origins, g.points_of)
    if merged is not None:
        g.regroup(merged)


def _settle(g, with_rough, p):
    """Heaps take one class; pieces that changed class join a neighbour."""
    g.cls, root = _settle_heaps(g.cls, g.count, g.sums[:, HEAP], g.sums[:, ROUGH] if with_rough else None,
                                g.bmin, g.bmax, p)
    if root is not None:
        g.regroup(root)


def _split_poles(g, p):
    """Poles standing in rubble become segments of their own (the pieces are measured anew)."""
    poles = _standing_in_rubble(g.xyz, g.raw, g.seg, g.cls, g.sums[:, HEAP], g.sums[:, COUNT], p)
    if poles:
        nxt = len(g.seg)
        g.raw, g.seg, g.cls, g.m, g.bmin, g.bmax, g.sums = _split_off(g.xyz, g.raw, g.seg, g.cls, nxt, g.m, poles)
        g.pieces = None
        g.fresh = False


def _attach_small(g, p):
    """Segments below ``min_points`` join the nearest segment of their class within reach."""
    small = g.count < p.min_points
    big = np.flatnonzero(~small)
    if not small.any() or not len(big):
        return
    root = np.arange(g.m, dtype=np.int64)
    _attach_fragments(big[np.argsort(g.bmin[big, 0], kind="stable")], small, g.bmin, g.bmax,
                      g.cls.astype(np.int64), float(p.fragment_reach), root)
    if (root != np.arange(g.m)).any():
        # the segments are the pieces of this regrouping
        dense, g.cls, g.m = _regroup(np.arange(g.m), root, g.cls)
        g.seg = dense[g.seg]
        g.bmin, g.bmax, g.sums = _group(dense, g.m, g.bmin, g.bmax, g.sums)
        g.measure()


@nb.njit(cache=True, parallel=True)
def _point_labels(raw, seg, seg_cls, new_id, codes, out_labels, out_codes):
    for i in nb.prange(raw.shape[0]):
        r = raw[i]
        if r < 0:
            out_labels[i] = -1
            out_codes[i] = codes[i]
        else:
            out_labels[i] = new_id[seg[r]]
            out_codes[i] = seg_cls[seg[r]]


def _result(g, codes, p):
    """The segments of at least ``min_points`` points, renumbered; their measures stay the same."""
    keep = g.count >= p.min_points
    new_id = np.full(g.m, -1, dtype=np.int64)
    new_id[keep] = np.arange(int(keep.sum()))
    n = len(g.xyz)
    labels = np.empty(n, dtype=np.int64)
    out_codes = np.empty(n, dtype=np.uint8)
    _point_labels(g.raw, g.seg, g.cls, new_id, np.asarray(codes, dtype=np.uint8), labels, out_codes)
    return Segments(labels, g.cls[keep], g.count[keep], g.bmin[keep], g.bmax[keep], g.centroid[keep],
                    g.obb_c[keep], g.obb_h[keep], g.yaw[keep], out_codes)


def segment(xyz: np.ndarray, codes: np.ndarray, params: SegmentParams | None = None,
            heap: np.ndarray | None = None, rough: np.ndarray | None = None,
            origins: np.ndarray | None = None) -> Segments:
    """Cut a classified cloud into objects: the paper's seed growth, then merging, wall joining,
    heaps and the shape check (see the steps above).

    Parameters
    ----------
    xyz : (N, 3) float array
        Point coordinates in local metres.
    codes : (N,) int array
        ASPRS class of each point (2 ground, 6 building, 5 vegetation, 1 other), as
        :func:`extractors.area.classify_area` gives them.
    params : SegmentParams, optional
        F, ``min_points`` and the gaps of the steps; the defaults are SSS's.
    heap : (N,) bool array, optional
        Points in area cells with many direction groups (``AreaResult.heap``); without it
        the heap step is skipped.
    rough : (N,) bool array, optional
        Points with a foliage-like neighbourhood (``AreaResult.rough``): a rough vegetation
        segment beside rubble keeps its class.
    origins : (S, 3) float array, optional
        Scanner positions in the cloud's frame; with them a wall piece also joins a piece on
        its line across a gap that no scanner could see.

    Returns
    -------
    segments : Segments
        Per point the object id (-1 for none) and the class after the shape check
        (``codes``); per object its class, point count, centroid, axis-aligned box and
        oriented box (principal axes of the footprint, vertical z).

    Examples
    --------
    >>> a = np.c_[np.linspace(0, 1, 50), np.zeros(50), np.zeros(50)]
    >>> s = segment(np.vstack([a, a + [3, 0, 0]]), np.full(100, 5), SegmentParams(min_points=10))
    >>> len(s), s.count.tolist(), s.area_class.tolist()
    (2, [50, 50], [5, 5])
    """
    p = params or SegmentParams()
    xyz = np.ascontiguousarray(xyz, dtype=np.float64)
    codes = np.asarray(codes)
    g = _grow(xyz, codes, heap, rough, p)
    if g.m > 1 and p.merge_gap is not None:
        _merge_close(g, p)
    else:
        g.group()
    g.measure()
    if g.m > 1 and p.wall_gap:
        _join_wall_pieces(g, origins, p)
    if g.m and heap is not None:
        _settle(g, rough is not None, p)
        _split_poles(g, p)
    if not g.fresh:
        g.measure()
    if g.m:
        g.cls = _check_shapes(g.cls, g.bmin, g.bmax, g.obb_h, p)
    if g.m > 1 and p.fragment_reach > 0:
        _attach_small(g, p)
    return _result(g, codes, p)

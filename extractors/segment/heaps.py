"""Heaps: rubble and crowns settle on one class, and poles standing in rubble are split off.

A heap is rubble with a few rough patches, or a crown with a few flat
leaves; the cell rule of area classification splits either one between
building and vegetation. Touching building and vegetation segments, each
mostly made of points from cells with many direction groups (``heap``),
take the class that holds most of their points. A pole or a trunk that
stands in rubble is joined to it by seed growth; the columns that rise well
above the heap's usual top become a segment of their own.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from ..pointcloud import AREA_CODES
from .grow import _roots, _union
from .measure import _group, _piece_sums

# A pole or a trunk standing in rubble: 0.5 m columns of a heap segment that rise at least
# 2 m above its usual top (the 90th percentile of the column tops), in a group of at most four
# columns; their points (and those of the columns around) above that top + 0.3 m are split off.
SPIKE_CELL = 0.5
SPIKE_RISE = 2.0
SPIKE_MAX_COLUMNS = 4


def _settle_heaps(cls, count, heaped, rough_count, bmin, bmax, p):
    """New classes for heaps, and the segments they merge into (roots, or None).

    ``count``, ``heaped`` and ``rough_count`` are per segment: its points, those in heap cells,
    the rough ones (or None). A rough vegetation piece is a tree or a bush beside the rubble,
    not part of it: it keeps its class. A piece that changes class joins its largest neighbour.
    """
    n = len(cls)
    foliage = np.zeros(n, dtype=bool)
    if rough_count is not None:
        foliage = (cls == AREA_CODES["vegetation"]) & (rough_count >= p.foliage_rough_fraction * np.maximum(count, 1))
    cand = np.flatnonzero(np.isin(cls, (AREA_CODES["building"], AREA_CODES["vegetation"]))
                          & (heaped > p.heap_fraction * np.maximum(count, 1)))
    if len(cand) < 2:
        return cls, None
    g = p.merge_gap or 0.0
    lo, hi = bmin[cand], bmax[cand]
    near = ((lo[:, None] <= hi[None] + g) & (lo[None] <= hi[:, None] + g)).all(axis=2)
    touch = near & (cls[cand][:, None] != cls[cand][None])
    parent = np.arange(n, dtype=np.int64)
    for i, j in zip(*np.nonzero(np.triu(touch, 1)), strict=True):
        _union(parent, cand[i], cand[j])
    root = _roots(parent)
    out = cls.copy()
    for r in np.unique(root[cand]):
        members = cand[root[cand] == r]
        if len(members) < 2:
            continue
        votes = {c: count[members[cls[members] == c]].sum() for c in (AREA_CODES["building"], AREA_CODES["vegetation"])}
        winner = max(votes, key=votes.get)
        out[members[~foliage[members]]] = winner
    # a piece that changed class joins the largest piece it touches that kept that class; the
    # pieces that kept their class stay apart (two rubble piles linked by a tree are two buildings)
    merged = np.arange(n, dtype=np.int64)
    changed = out[cand] != cls[cand]
    for i in np.flatnonzero(changed):
        js = np.flatnonzero(near[i] & ~changed & (out[cand] == out[cand[i]]))
        if len(js):
            _union(merged, cand[i], cand[js[np.argmax(count[cand][js])]])
    return out, _roots(merged)


def _spikes(q, p):
    """Index arrays (into ``q``, the points of one heap segment) of the poles standing in it."""
    ij = np.floor((q[:, :2] - q[:, :2].min(axis=0)) / SPIKE_CELL).astype(np.int64)
    top = np.full(tuple(ij.max(axis=0) + 1), -np.inf)
    np.maximum.at(top, (ij[:, 0], ij[:, 1]), q[:, 2])
    occupied = np.isfinite(top)
    usual = np.percentile(top[occupied], 90)
    spike = occupied & (top > usual + SPIKE_RISE)
    if not spike.any():
        return []
    out = []
    region, k = ndimage.label(spike, np.ones((3, 3)))
    for r in range(1, k + 1):
        cells = region == r
        if cells.sum() > SPIKE_MAX_COLUMNS:
            continue
        # with the columns around: a pole on a cell edge spreads over both
        cells = ndimage.binary_dilation(cells, np.ones((3, 3)))
        sel = cells[ij[:, 0], ij[:, 1]] & (q[:, 2] > usual + 0.3)
        if sel.sum() >= p.min_points:
            out.append(np.flatnonzero(sel))
    return out


def _standing_in_rubble(xyz, raw, seg, cls, heaped, count, p):
    """Points of poles and trunks that seed growth joined to the rubble they stand in, as a list of
    index arrays (one per pole); a heap segment is mostly made of points in heap cells."""
    cand = np.flatnonzero((cls == AREA_CODES["building"]) & (heaped > p.heap_fraction * np.maximum(count, 1))
                          & (count >= 10 * p.min_points))
    if len(cand) == 0:
        return []
    # the points of the candidate pieces only (a mask per piece; the extra last entry takes raw = -1)
    idx = np.flatnonzero(np.r_[np.isin(seg, cand), False][raw])
    point_seg = seg[raw[idx]]
    order = np.argsort(point_seg, kind="stable")
    idx, point_seg = idx[order], point_seg[order]
    starts = np.searchsorted(point_seg, cand)
    out = []
    for a, b in zip(starts, np.r_[starts[1:], len(idx)], strict=True):
        m = idx[a:b]
        out += [m[sel] for sel in _spikes(xyz[m], p)]
    return out


def _split_off(xyz, raw, seg, cls, nxt, m, parts):
    """Each index array of ``parts`` becomes a piece and a building segment of its own; returns the
    new piece labels, piece map, classes, segment count and the segments' boxes and sums."""
    raw = raw.copy()
    for k, pts in enumerate(parts):
        raw[pts] = nxt + k
    seg = np.r_[seg, m + np.arange(len(parts))]
    cls = np.r_[cls, np.full(len(parts), AREA_CODES["building"], np.uint8)]
    bmin0, bmax0, sums0 = _piece_sums(xyz, raw, nxt + len(parts))
    bmin, bmax, sums = _group(seg, m + len(parts), bmin0, bmax0, sums0)
    return raw, seg, cls, m + len(parts), bmin, bmax, sums

"""Wall joining: building pieces brought together along their walls, across openings and hidden gaps.

A wall breaks at every door and window, and seed growth makes each stretch
of it a piece of its own. A wall piece (a thin, tall slab) therefore reaches
``wall_gap`` further along its length and 0.5 m across it, and joins the
building pieces it meets.

Far from the scanner a wall is also broken by whatever stands in front of
it. With the scanner origins, two pieces of one straight wall, or a wall
piece and the outer face of an L of walls on its line, join across a gap of
up to ``WALL_HIDDEN_GAP`` times ``wall_gap`` when every point of the gap is
hidden from every scanner by the box of some other object: the scanner could
not have seen a wall there, so the gap is no evidence of two buildings.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..pointcloud import AREA_CODES
from .grow import _roots, _union

# Two wall pieces are on one line when their directions differ by less than this (degrees)
# and the centre of each is within this distance (m) of the other's line.
WALL_LINE_TURN_DEG = 5.0
WALL_LINE_OFFSET = 0.3
# A wall piece is at least this tall for its length (a far piece between windows is about 0.2;
# a cable 8 m long sags 0.25 m, 0.03).
WALL_MIN_ASPECT = 0.1
# A wall piece is at least this long (m).
WALL_MIN_LENGTH = 1.0
# Two pieces of one wall line join across a hidden gap of up to this many times wall_gap.
WALL_HIDDEN_GAP = 3.0
# A line is a piece's outer face when at most this share of its points lies on the far side.
WALL_FACE_STRAY = 0.05


class Layout(NamedTuple):
    """The segments as wall joining sees them (one row each)."""

    cls: np.ndarray     # (m,) ASPRS code
    bmin: np.ndarray    # (m, 3) box of the points that reach out (not those at ground level)
    bmax: np.ndarray    # (m, 3)
    obb_c: np.ndarray   # (m, 3) oriented box: centre,
    obb_h: np.ndarray   # (m, 3) half extents along (major, minor, z)
    yaw: np.ndarray     # (m,) and direction of the major axis, radians
    count: np.ndarray   # (m,) points


def _gap_hidden(lay, a, b, ends, origins, p, samples=5, margin=0.5):
    """Whether every point of the gap ``ends`` = (lo_end, hi_end) (along wall piece ``a``'s
    line, from its centre) between ``a`` and piece ``b`` is hidden from every scanner by the box
    of some other object."""
    lo_end, hi_end = ends
    c, sn = math.cos(lay.yaw[a]), math.sin(lay.yaw[a])
    z = 0.5 * (max(lay.bmin[a, 2], lay.bmin[b, 2]) + min(lay.bmax[a, 2], lay.bmax[b, 2]))
    t = lo_end + (hi_end - lo_end) * (np.arange(samples) + 0.5) / samples
    q = np.c_[lay.obb_c[a, 0] + t * c, lay.obb_c[a, 1] + t * sn, np.full(samples, z)]
    occ = np.flatnonzero((lay.cls != AREA_CODES["ground"]) & (lay.count >= p.min_points))
    occ = occ[(occ != a) & (occ != b)]
    if len(occ) == 0:
        return False
    lo, hi = lay.bmin[occ], lay.bmax[occ]
    for o in np.asarray(origins, dtype=float).reshape(-1, 3):
        d = q - o                                   # (samples, 3)
        length = np.linalg.norm(d, axis=1)
        # slab test of each sight line against each box
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / d
            t0 = (lo[None] - o) * inv[:, None]      # (samples, boxes, 3)
            t1 = (hi[None] - o) * inv[:, None]
        t0 = np.where(np.isnan(t0), -np.inf, t0)
        t1 = np.where(np.isnan(t1), np.inf, t1)
        enter = np.minimum(t0, t1).max(axis=2)
        leave = np.maximum(t0, t1).min(axis=2)
        hit = (enter <= leave) & (leave >= 0) & (enter <= (1 - margin / np.maximum(length, margin))[:, None])
        if not hit.any(axis=1).all():
            return False
    return True


def _face_gap(lay, a, q, p):
    """The gap (lo_end, hi_end along ``a``'s line) between wall piece ``a`` and the points ``q``
    of another piece whose outer face continues ``a``'s line, or None.

    The face is a stretch of wall along the line (at least ``min_points`` points over at least
    a wall's length beyond ``a``'s end), not a wall across it, and an outer one: the line does
    not cross the other piece (its roof, its inner walls).
    """
    half = lay.obb_h[a, 0]
    ca, sa = math.cos(lay.yaw[a]), math.sin(lay.yaw[a])
    qt = (q[:, 0] - lay.obb_c[a, 0]) * ca + (q[:, 1] - lay.obb_c[a, 1]) * sa
    qo = -(q[:, 0] - lay.obb_c[a, 0]) * sa + (q[:, 1] - lay.obb_c[a, 1]) * ca
    on = (np.abs(qo) < WALL_LINE_OFFSET) & (np.abs(qt) > half)
    ahead, behind = on & (qt > 0), on & (qt < 0)
    forward = ahead.sum() >= behind.sum()
    side = ahead if forward else behind
    if side.sum() < p.min_points or np.ptp(qt[side]) < WALL_MIN_LENGTH:
        return None
    if min((qo > WALL_LINE_OFFSET).mean(), (qo < -WALL_LINE_OFFSET).mean()) > WALL_FACE_STRAY:
        return None
    near = qt[side].min() if forward else qt[side].max()
    g = abs(near) - half
    if not p.wall_gap < g <= WALL_HIDDEN_GAP * p.wall_gap:
        return None
    return (half, near) if near > 0 else (near, -half)


def _hidden_on_line(lay, s, o, origins, p, gz, points_of):
    """Pairs (wall piece in ``s``, other building piece in ``o``) where the wall's line is an
    outer face of the other (see :func:`_face_gap`) across a gap that no scanner could see: the
    far part of a building seen through two openings is often one wall piece and an L of two
    walls. ``points_of(k)`` gives the points of piece ``k``."""
    bmin, bmax, count = lay.bmin, lay.bmax, lay.count
    s = s[count[s] >= p.min_points]
    # pieces whose points all lie near the ground have no raised box
    o = o[(count[o] >= p.min_points) & np.isfinite(bmin[o]).all(axis=1) & np.isfinite(bmax[o]).all(axis=1)]
    if len(s) == 0 or len(o) == 0:
        return []
    # cheap test first: the corners of the others' boxes, in each wall's frame
    cx = np.stack([bmin[o, 0], bmin[o, 0], bmax[o, 0], bmax[o, 0]], axis=1)   # (others, 4)
    cy = np.stack([bmin[o, 1], bmax[o, 1], bmin[o, 1], bmax[o, 1]], axis=1)
    c, sn = np.cos(lay.yaw[s])[:, None, None], np.sin(lay.yaw[s])[:, None, None]
    dx = cx[None] - lay.obb_c[s, 0][:, None, None]
    dy = cy[None] - lay.obb_c[s, 1][:, None, None]
    t = c * dx + sn * dy                                                     # (walls, others, 4)
    off = -sn * dx + c * dy
    h = lay.obb_h[s, 0][:, None]
    tmin, tmax = t.min(axis=2), t.max(axis=2)
    gap = np.where(tmin > h, tmin - h, np.where(tmax < -h, -h - tmax, 0.0))
    zmeet = (bmin[o][None, :, 2] <= bmax[s][:, None, 2] + gz) & (bmin[s][:, None, 2] <= bmax[o][None, :, 2] + gz)
    cand = ((off.min(axis=2) <= WALL_LINE_OFFSET) & (off.max(axis=2) >= -WALL_LINE_OFFSET) & zmeet
            & (gap <= WALL_HIDDEN_GAP * p.wall_gap) & (np.maximum(tmin - h, -h - tmax) > p.wall_gap))
    pairs = []
    for i, j in zip(*np.nonzero(cand), strict=True):
        a, k = s[i], o[j]
        ends = _face_gap(lay, a, points_of(k), p)
        if ends is not None and _gap_hidden(lay, a, k, ends, origins, p):
            pairs.append((a, k))
    return pairs


def _hidden_between_slabs(lay, s, gz, origins, p):
    """Pairs of wall pieces in ``s`` on one straight line, across a gap that no scanner could see."""
    ys, cs_, half = lay.yaw[s], lay.obb_c[s], lay.obb_h[s, 0]
    turn = np.abs(((ys[:, None] - ys[None]) + np.pi / 2) % np.pi - np.pi / 2)
    d = cs_[None, :, :2] - cs_[:, None, :2]
    off = np.abs(-np.sin(ys)[:, None] * d[..., 0] + np.cos(ys)[:, None] * d[..., 1])
    along = np.cos(ys)[:, None] * d[..., 0] + np.sin(ys)[:, None] * d[..., 1]
    gap = np.abs(along) - half[:, None] - half[None]
    bmin, bmax = lay.bmin[s], lay.bmax[s]
    zmeet = (bmin[None, :, 2] <= bmax[:, None, 2] + gz) & (bmin[:, None, 2] <= bmax[None, :, 2] + gz)
    line = ((turn < np.radians(WALL_LINE_TURN_DEG)) & (off < WALL_LINE_OFFSET) & (gap > p.wall_gap)
            & (gap <= WALL_HIDDEN_GAP * p.wall_gap) & zmeet)
    pairs = []
    for i, j in zip(*np.nonzero(np.triu(line, 1)), strict=True):
        h = half[i]
        ends = (h, along[i, j] - half[j]) if along[i, j] > 0 else (along[i, j] + half[j], -h)
        if _gap_hidden(lay, s[i], s[j], ends, origins, p):
            pairs.append((s[i], s[j]))
    return pairs


def _lengthened_meet(lay, s, b, gz, p):
    """Which building pieces ``b`` meet (rows: the lengthened piece, columns: the piece as it is),
    the wall pieces ``s`` lengthened by ``wall_gap`` along and 0.5 m across."""
    lo, hi = lay.bmin.copy(), lay.bmax.copy()
    c, sn = np.cos(lay.yaw[s]), np.sin(lay.yaw[s])
    along = lay.obb_h[s, 0] + p.wall_gap
    across = lay.obb_h[s, 1] + 0.5
    # the axis-aligned box of the lengthened slab
    ex = np.abs(c) * along + np.abs(sn) * across
    ey = np.abs(sn) * along + np.abs(c) * across
    lo[s, 0], hi[s, 0] = lay.obb_c[s, 0] - ex, lay.obb_c[s, 0] + ex
    lo[s, 1], hi[s, 1] = lay.obb_c[s, 1] - ey, lay.obb_c[s, 1] + ey
    # a lengthened piece must meet another piece as it is (two lengthened walls would bridge twice the gap)
    bmin, bmax = lay.bmin[b], lay.bmax[b]
    meet = ((lo[b][:, None, :2] <= bmax[None, :, :2]) & (bmin[None, :, :2] <= hi[b][:, None, :2])).all(axis=2)
    meet &= (bmin[None, :, 2] <= bmax[:, None, 2] + gz) & (bmin[:, None, 2] <= bmax[None, :, 2] + gz)
    return meet


def _join_walls(lay, p, origins=None, points_of=None):
    """Roots (piece -> root piece) after joining building pieces along walls, or None when nothing joins.

    ``origins`` (scanner positions) enable the joins across hidden gaps between wall pieces, and
    ``points_of`` (piece -> its points) those between a wall piece and the face of another piece.
    """
    # a wall piece is a thin slab, not a line: a cable hung between two buildings is as thin, but
    # low for its length, and must not join them
    slab = ((lay.cls == AREA_CODES["building"]) & (2 * lay.obb_h[:, 1] < p.slab_max_thickness)
            & (2 * lay.obb_h[:, 0] >= WALL_MIN_LENGTH) & (lay.obb_h[:, 2] >= WALL_MIN_ASPECT * lay.obb_h[:, 0]))
    if not slab.any():
        return None
    s = np.flatnonzero(slab)
    b = np.flatnonzero(lay.cls == AREA_CODES["building"])
    gz = max(p.merge_gap or 0.0, p.merge_gap_z)
    meet = _lengthened_meet(lay, s, b, gz, p)
    # two pieces of one straight wall, far from the scanner, are broken by whatever stands in front of it
    hidden = []
    if origins is not None:
        hidden = _hidden_between_slabs(lay, s, gz, origins, p)
        if points_of is not None:
            hidden += _hidden_on_line(lay, s, b[~slab[b]], origins, p, gz, points_of)
    n = len(lay.cls)
    parent = np.arange(n, dtype=np.int64)
    for i, j in zip(*np.nonzero(meet | meet.T), strict=True):
        if i < j:
            _union(parent, b[i], b[j])
    for i, j in hidden:
        _union(parent, i, j)
    root = _roots(parent)
    return root if (root != np.arange(n)).any() else None

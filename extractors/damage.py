"""The damage stage: each building's damage state from its own points, as a terrestrial scan shows it.

Two measures, both read from the street:

1. **Wall share**, the share of the building's points on vertical surfaces
   (normals with ``|n_z|`` below ``wall_max_nz``). A standing building is
   mostly walls; a collapsed one is a pile of slabs and blocks lying every
   way, and has almost none.
2. **Roofline**: the building's footprint rectangle (the least-area one
   around its points), the points within ``side_band`` of each side (that
   side's facade), and the highest point of each ``column``-wide strip of
   it. On a whole building they trace a straight line, the top of the wall
   or the eaves; sagging roof slabs and missing wall pieces break it. The
   measure is the share of columns whose top lies more than
   ``roofline_tolerance`` from the side's median top, averaged over the
   sides seen in at least ``min_columns`` columns.

A building is *collapsed* below ``collapsed_wall_share``, *damaged* when its
roofline measure exceeds ``damaged_roofline``, and *intact* otherwise: the
three states of OpenStreetMap's damage mapping (intact, damaged, destroyed),
which is as fine as one scan's geometry can tell. Light damage (cracks, a
few missing pieces) looks intact, and medium damage is not told from heavy.
A building seen in fewer than ``min_points`` points, or with no side seen
well enough, gets no estimate. Scans from above see roofs and no walls; the
airborne profile turns the stage off.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from .model import DAMAGE_STATES
from .params import DamageParams
from .pointcloud import AREA_CODES

NO_ESTIMATE = -1


@dataclass
class DamageResult:
    """Per object of the segmentation: its damage state and the two measures (NaN where not measured)."""

    state: np.ndarray        # (m,) int8: index into DAMAGE_STATES, NO_ESTIMATE for none
    wall_share: np.ndarray   # (m,) float64
    roofline: np.ndarray     # (m,) float64

    def state_name(self, k: int) -> str | None:
        """The damage state of object ``k``, or None when it has no estimate."""
        s = int(self.state[k])
        return None if s == NO_ESTIMATE else DAMAGE_STATES[s]


def footprint_rectangle(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """The least-area rectangle around points seen from above.

    One side of it lies along an edge of the convex hull, so each hull edge's
    direction is tried (rotating calipers). A building's walls are its sides,
    whatever its orientation, where the principal axes of a nearly square
    footprint point anywhere.

    Parameters
    ----------
    xy : (n, 2) array

    Returns
    -------
    centre : (2,) array
    half : (2,) array
        Half extents along the rectangle's axes, the longer first.
    yaw : float
        The direction of the longer axis, radians from +x toward +y, in [0, pi).

    Examples
    --------
    >>> t = np.radians(30)
    >>> turn = [[np.cos(t), np.sin(t)], [-np.sin(t), np.cos(t)]]
    >>> corners = np.array([[0, 0], [10, 0], [10, 4], [0, 4], [5, 2]]) @ turn
    >>> centre, half, yaw = footprint_rectangle(corners)
    >>> half.round(6).tolist(), round(float(np.degrees(yaw)), 6)
    ([5.0, 2.0], 30.0)
    """
    xy = np.asarray(xy, dtype=np.float64)
    try:
        hull = xy[ConvexHull(xy).vertices]
    except (QhullError, ValueError):          # fewer than three points, or all on a line
        hull = xy
    edges = np.diff(np.vstack([hull, hull[:1]]), axis=0)
    angles = np.unique(np.mod(np.arctan2(edges[:, 1], edges[:, 0]), np.pi / 2))
    if not len(angles):
        angles = np.zeros(1)
    c, s = np.cos(angles), np.sin(angles)
    u = hull[:, :1] * c + hull[:, 1:] * s          # (h, a): along each candidate axis
    v = -hull[:, :1] * s + hull[:, 1:] * c
    area = (u.max(0) - u.min(0)) * (v.max(0) - v.min(0))
    k = int(np.argmin(area))
    a, half_uv = angles[k], np.array([u[:, k].max() - u[:, k].min(), v[:, k].max() - v[:, k].min()]) / 2
    mid = np.array([(u[:, k].max() + u[:, k].min()) / 2, (v[:, k].max() + v[:, k].min()) / 2])
    centre = np.array([mid[0] * np.cos(a) - mid[1] * np.sin(a), mid[0] * np.sin(a) + mid[1] * np.cos(a)])
    if half_uv[1] > half_uv[0]:
        half_uv, a = half_uv[::-1], a + np.pi / 2
    return centre, half_uv, float(np.mod(a, np.pi))


def roofline_breaks(xyz: np.ndarray, p: DamageParams | None = None) -> float:
    """The share of facade columns whose top breaks the roofline, averaged over the sides seen; NaN for none.

    Parameters
    ----------
    xyz : (n, 3) array
        One building's points.
    p : DamageParams, optional
        ``side_band``, ``column``, ``min_columns`` and ``roofline_tolerance`` (the defaults when None).

    Examples
    --------
    A box-shaped building 10 x 6 m and 6 m high, its walls sampled every 10 cm, then the same with every other
    metre of one long wall's top half a metre lower: four of that side's ten columns break (the corner
    columns hold the end walls' tops), and the other three sides are whole:

    >>> g = np.arange(0, 1, 0.01)
    >>> def walls(top):
    ...     u, z = np.meshgrid(g * 10, g * 6)
    ...     keep = z <= top(u)
    ...     v, w = np.meshgrid(g * 6, g * 6)
    ...     return np.vstack([np.c_[u[keep], 0 * u[keep], z[keep]], np.c_[u.ravel(), 6 + 0 * u.ravel(), w.ravel()],
    ...                       np.c_[0 * v.ravel(), v.ravel(), w.ravel()],
    ...                       np.c_[10 + 0 * v.ravel(), v.ravel(), w.ravel()]])
    >>> float(roofline_breaks(walls(lambda u: 6 + 0 * u)))
    0.0
    >>> round(float(roofline_breaks(walls(lambda u: 6 - 0.5 * (np.floor(u) % 2)))), 2)
    0.1
    """
    p = p or DamageParams()
    xyz = np.asarray(xyz, dtype=np.float64)
    centre, half, yaw = footprint_rectangle(xyz[:, :2])
    c, s = np.cos(yaw), np.sin(yaw)
    d = xyz[:, :2] - centre
    uv = np.c_[d[:, 0] * c + d[:, 1] * s, -d[:, 0] * s + d[:, 1] * c]
    shares = []
    for axis in (0, 1):
        along = uv[:, 1 - axis] + half[1 - axis]
        columns = max(1, int(np.ceil(2 * half[1 - axis] / p.column)))
        for sign in (-1.0, 1.0):
            near = np.abs(uv[:, axis] - sign * half[axis]) < p.side_band
            if not near.any():
                continue
            col = np.minimum((along[near] / p.column).astype(np.int64), columns - 1)
            tops = np.full(columns, -np.inf)
            np.maximum.at(tops, col, xyz[near, 2])
            tops = tops[np.isfinite(tops)]
            if len(tops) >= p.min_columns:
                shares.append(float((np.abs(tops - np.median(tops)) > p.roofline_tolerance).mean()))
    return float(np.mean(shares)) if shares else float("nan")


def estimate_damage(xyz: np.ndarray, normals: np.ndarray, labels: np.ndarray, area_class: np.ndarray,
                    p: DamageParams | None = None) -> DamageResult:
    """The damage state of every building object of a segmentation.

    Parameters
    ----------
    xyz, normals : (n, 3) arrays
        The points and their unit normals.
    labels : (n,) int array
        Each point's object, -1 for none.
    area_class : (m,) int array
        Each object's ASPRS code; only buildings (6) are judged.
    p : DamageParams, optional
        The defaults when None.

    Returns
    -------
    damage : DamageResult

    Examples
    --------
    A standing box of walls, and a pile of slabs lying every way:

    >>> rng = np.random.default_rng(0)
    >>> g = np.arange(0, 1, 0.01)
    >>> u, z = np.meshgrid(g * 10, g * 6)
    >>> wall = np.c_[u.ravel(), 0 * u.ravel(), z.ravel()]
    >>> end = wall[:, [1, 0, 2]] * [1, 0.6, 1]
    >>> box = np.vstack([wall, wall + [0, 6, 0], end, end + [10, 0, 0]])
    >>> box_n = np.repeat([[0, 1, 0], [0, 1, 0], [1, 0, 0], [1, 0, 0]], len(wall), axis=0).astype(float)
    >>> pile = rng.uniform([20, 0, 0], [30, 6, 2], (4000, 3))
    >>> pile_n = rng.normal(size=(4000, 3)); pile_n[:, 2] = np.abs(pile_n[:, 2]) + 1.5
    >>> pile_n /= np.linalg.norm(pile_n, axis=1, keepdims=True)
    >>> d = estimate_damage(np.vstack([box, pile]), np.vstack([box_n, pile_n]),
    ...                     np.r_[np.zeros(len(box), int), np.ones(4000, int)], np.array([6, 6]))
    >>> d.state_name(0), d.state_name(1), float(d.wall_share[0])
    ('intact', 'collapsed', 1.0)
    """
    p = p or DamageParams()
    m = len(area_class)
    state = np.full(m, NO_ESTIMATE, dtype=np.int8)
    wall_share = np.full(m, np.nan)
    roofline = np.full(m, np.nan)
    if not p.enabled:
        return DamageResult(state, wall_share, roofline)
    labels = np.asarray(labels)
    is_building = np.r_[False, np.asarray(area_class) == AREA_CODES["building"]]   # by label + 1: -1 is none
    in_building = np.flatnonzero(is_building[labels + 1])
    # a stable sort of 16-bit keys is a radix sort
    keys = labels[in_building].astype(np.int16 if m < 2**15 else np.int64)
    order = in_building[np.argsort(keys, kind="stable")]
    ids, starts = np.unique(labels[order], return_index=True)
    bounds = np.r_[starts, len(order)]
    for k, obj in enumerate(ids.tolist()):
        rows = order[bounds[k]:bounds[k + 1]]
        if len(rows) < p.min_points:
            continue
        wall_share[obj] = float((np.abs(normals[rows, 2]) < p.wall_max_nz).mean())
        roofline[obj] = roofline_breaks(xyz[rows], p)
        if wall_share[obj] < p.collapsed_wall_share:
            state[obj] = DAMAGE_STATES.index("collapsed")
        elif np.isfinite(roofline[obj]):
            state[obj] = DAMAGE_STATES.index("damaged" if roofline[obj] > p.damaged_roofline else "intact")
    return DamageResult(state, wall_share, roofline)


__all__ = ["DAMAGE_STATES", "NO_ESTIMATE", "DamageResult", "estimate_damage", "footprint_rectangle",
           "roofline_breaks"]

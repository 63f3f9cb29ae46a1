"""Object kinds: each segment named more finely than its area class, from its boxes and its damage.

The paper foresees a step after segmentation that names the objects; the
sizes are those of the things themselves, not of any one scene:

- vegetation: a tree when it stands at least ``tree_min_height`` tall, else a bush;
- other: a pole when thin and tall, a cable when thin, long and flat, a vehicle
  when its oriented box has a car's to a van's length, width and height, else other;
- building: a debris heap when the damage stage judged it collapsed, else a building;
- ground stays ground.

Arrays in, an array of names out (:data:`KINDS`).
"""

from __future__ import annotations

import numpy as np

from .params import KindParams
from .pointcloud import ASPRS_BUILDING, ASPRS_GROUND, ASPRS_OTHER, ASPRS_VEGETATION

# a dense grid of lowest ground points up to this many columns (80 MB), a sort beyond
DENSE_COLUMNS = 10_000_000
GROUND_SAMPLE = 1_000_000   # ground points read for the clearance, at most (about)
KINDS = ("ground", "building", "debris heap", "tree", "bush", "vehicle", "pole", "cable", "other")


def ground_clearance(bbox_min: np.ndarray, centroid: np.ndarray, ground_xyz: np.ndarray,
                     cell: float = 2.0) -> np.ndarray:
    """How high (m) each object's lowest point lies above the ground under its centroid: the lowest
    ground point of the nearest ``cell`` column that holds ground. NaN without ground points.

    Examples
    --------
    >>> ground = np.c_[np.random.default_rng(0).uniform(0, 20, (500, 2)), np.zeros(500)]
    >>> ground_clearance(np.array([[5, 5, 0.1], [9, 9, 4.0]]), np.array([[5, 5, 1], [9, 9, 4]]), ground).round(2)
    array([0.1, 4. ])
    """
    bbox_min = np.asarray(bbox_min, dtype=np.float64).reshape(-1, 3)
    if len(ground_xyz) == 0:
        return np.full(len(bbox_min), np.nan)
    from scipy.spatial import cKDTree

    # every k-th of at most a million ground points: a column's lowest point moves by the noise, far
    # under the clearances it is compared with, and a 10M-point scan's ground costs no more than 1M
    ground_xyz = np.asarray(ground_xyz)[::max(1, len(ground_xyz) // GROUND_SAMPLE)]
    ij = np.floor(ground_xyz[:, :2] * (1.0 / cell)).astype(np.int64)
    base = ij.min(axis=0)
    ij -= base
    rows = int(ij[:, 1].max()) + 1
    key = ij[:, 0] * rows + ij[:, 1]           # one integer per column
    ncols = (int(ij[:, 0].max()) + 1) * rows
    if ncols <= DENSE_COLUMNS:
        lowest = np.full(ncols, np.inf)
        np.minimum.at(lowest, key, ground_xyz[:, 2])
        columns = np.flatnonzero(np.isfinite(lowest))
        lowest = lowest[columns]
    else:                                      # a wide, sparse extent: sort the columns instead
        order = np.argsort(key)
        key = key[order]
        starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
        lowest = np.minimum.reduceat(ground_xyz[order, 2], starts)
        columns = key[starts]
    centres = (np.c_[columns // rows, columns % rows] + base + 0.5) * cell
    _, nearest = cKDTree(centres).query(np.asarray(centroid, dtype=np.float64)[:, :2])
    return bbox_min[:, 2] - lowest[nearest]


def object_kinds(area_class: np.ndarray, obb_half: np.ndarray, bbox_min: np.ndarray, bbox_max: np.ndarray,
                 collapsed: np.ndarray | None = None, params: KindParams | None = None,
                 clearance: np.ndarray | None = None) -> np.ndarray:
    """The kind of each object (one of :data:`KINDS`).

    Parameters
    ----------
    area_class : (m,) int array
        ASPRS code of each object (2 ground, 6 building, 5 vegetation, 1 other).
    obb_half : (m, 3) float array
        Half extents of the oriented boxes along (major, minor, z), m.
    bbox_min, bbox_max : (m, 3) float arrays
        Axis-aligned boxes, m.
    collapsed : (m,) bool array, optional
        Buildings the damage stage judged collapsed.
    params : KindParams, optional
        The sizes; the defaults by default.
    clearance : (m,) float array, optional
        Each object's height above the ground (:func:`ground_clearance`): a cable hangs at least
        ``cable_min_clearance`` high, a pole and a vehicle stand within ``standing_clearance`` of it.

    Returns
    -------
    kinds : (m,) object array of str

    Examples
    --------
    >>> cls = np.array([5, 5, 1, 1, 1, 6])
    >>> half = np.array([[3, 3, 4], [1, 1, 0.7], [2.2, 0.9, 0.8], [0.15, 0.1, 4], [6, 0.05, 0.2], [8, 6, 5]])
    >>> lo = np.zeros((6, 3)); hi = 2 * half
    >>> object_kinds(cls, half, lo, hi, collapsed=np.array([0, 0, 0, 0, 0, 1], bool)).tolist()
    ['tree', 'bush', 'vehicle', 'pole', 'cable', 'debris heap']
    """
    p = params or KindParams()
    area_class = np.asarray(area_class)
    half = np.asarray(obb_half, dtype=np.float64).reshape(-1, 3)
    height = np.asarray(bbox_max, dtype=np.float64)[:, 2] - np.asarray(bbox_min, dtype=np.float64)[:, 2]
    length, width = 2 * half[:, 0], 2 * half[:, 1]
    kinds = np.full(len(area_class), "other", dtype=object)
    kinds[area_class == ASPRS_GROUND] = "ground"
    building = area_class == ASPRS_BUILDING
    kinds[building] = "building"
    if collapsed is not None:
        kinds[building & np.asarray(collapsed, bool)] = "debris heap"
    veg = area_class == ASPRS_VEGETATION
    kinds[veg] = np.where(height[veg] >= p.tree_min_height, "tree", "bush")
    other = area_class == ASPRS_OTHER
    standing = hanging = np.ones(len(area_class), dtype=bool)
    if clearance is not None:
        c = np.nan_to_num(np.asarray(clearance, dtype=np.float64), nan=0.0)
        standing, hanging = c <= p.standing_clearance, c >= p.cable_min_clearance
    pole = other & standing & (length <= p.pole_max_width) & (height >= p.pole_min_height)
    cable = other & hanging & ~pole & (width <= p.cable_max_width) & (length >= p.cable_min_length) & \
        (height <= p.cable_max_height)
    vehicle = other & standing & ~pole & ~cable & _within(length, p.vehicle_min_length, p.vehicle_max_length) & \
        _within(width, p.vehicle_min_width, p.vehicle_max_width) & \
        _within(height, p.vehicle_min_height, p.vehicle_max_height)
    kinds[pole], kinds[cable], kinds[vehicle] = "pole", "cable", "vehicle"
    return kinds


def _within(v: np.ndarray, lo: float, hi: float) -> np.ndarray:
    return (v >= lo) & (v <= hi)

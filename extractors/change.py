"""Change between two scans of one site: the same objects matched by footprint overlap, and how they changed.

Two semantic models of the same site, from other positions or after an aftershock, hold the
same buildings under other ids and with boxes measured anew. Objects of one area class are paired
by the overlap of their footprints (IoU of the boxes seen from above, at least ``min_iou``), one to
one so that the total overlap is largest; what the later scan shows is recorded per pair, the
height lost first (a collapse between the scans).

A collapsed building seldom comes out of the later scan as one segment (rubble merges with its
neighbours or falls apart into pieces), so :func:`height_loss_in_footprints` reads the later
cloud itself: how high its points still reach inside each earlier footprint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment


@dataclass(frozen=True)
class Match:
    """An object of the earlier scan and the same object in the later one."""

    before: int          # object id in the earlier model
    after: int           # object id in the later model
    iou: float           # footprint overlap
    height_before: float
    height_after: float

    @property
    def height_loss(self) -> float:
        """The fraction of its height the object lost, from 0 (none, or it grew) to 1."""
        return height_loss(self.height_before, self.height_after)


def height_loss(before: float, after: float) -> float:
    """The fraction of the height ``before`` that ``after`` lost, from 0 (none, or it grew) to 1.

    Examples
    --------
    >>> height_loss(12.0, 3.0), height_loss(6.0, 7.0), height_loss(0.0, 1.0)
    (0.75, 0.0, 0.0)
    """
    if before <= 0:
        return 0.0
    return float(max(0.0, min(1.0, (before - after) / before)))


def footprint_iou(a_min: np.ndarray, a_max: np.ndarray, b_min: np.ndarray, b_max: np.ndarray) -> np.ndarray:
    """The IoU of every pair of boxes seen from above.

    Parameters
    ----------
    a_min, a_max : (m, 2 or 3) array
        The first boxes' corners (z ignored).
    b_min, b_max : (n, 2 or 3) array
        The second boxes' corners.

    Returns
    -------
    iou : (m, n) float64 array

    Examples
    --------
    >>> footprint_iou(np.array([[0, 0]]), np.array([[10, 10]]), np.array([[5, 0], [20, 20]]),
    ...               np.array([[15, 10], [30, 30]])).round(3).tolist()
    [[0.333, 0.0]]
    """
    a0, a1 = np.asarray(a_min, float)[:, None, :2], np.asarray(a_max, float)[:, None, :2]
    b0, b1 = np.asarray(b_min, float)[None, :, :2], np.asarray(b_max, float)[None, :, :2]
    inter = np.prod(np.clip(np.minimum(a1, b1) - np.maximum(a0, b0), 0, None), axis=2)
    area_a = np.prod(a1 - a0, axis=2)
    area_b = np.prod(b1 - b0, axis=2)
    union = area_a + area_b - inter
    return np.divide(inter, union, out=np.zeros_like(inter), where=union > 0)


def match_objects(before, after, *, area_class: str = "building", min_iou: float = 0.5) -> list[Match]:
    """Pair the objects of one class seen in two scans of a site.

    Parameters
    ----------
    before, after : SemanticModel
        The earlier and the later scan's models, in the same coordinates.
    area_class : str, optional
        The class whose objects are paired.
    min_iou : float, optional
        The least footprint overlap of a pair; smaller ones stay unmatched (a new or a vanished object).

    Returns
    -------
    matches : list of Match
        One to one, the total overlap largest (the assignment problem), sorted by the earlier id.

    Examples
    --------
    >>> from extractors.model import SemanticModel, SemanticObject
    >>> def house(i, x, top):
    ...     return SemanticObject(id=i, area_class="building", bbox_min=[x, 0, 0], bbox_max=[x + 10, 8, top],
    ...                           points=500, centroid=[x + 5, 4, top / 2])
    >>> before = SemanticModel(source="monday", objects=[house(0, 0, 9), house(1, 30, 6)])
    >>> after = SemanticModel(source="tuesday", objects=[house(7, 31, 6), house(8, 0.5, 3)])
    >>> [(m.before, m.after, round(m.height_loss, 2)) for m in match_objects(before, after)]
    [(0, 8, 0.67), (1, 7, 0.0)]
    """
    a = [o for o in before.objects if o.area_class == area_class]
    b = [o for o in after.objects if o.area_class == area_class]
    if not a or not b:
        return []
    iou = footprint_iou(np.array([o.bbox_min for o in a]), np.array([o.bbox_max for o in a]),
                        np.array([o.bbox_min for o in b]), np.array([o.bbox_max for o in b]))
    rows, cols = linear_sum_assignment(-iou)
    out = [Match(a[i].id, b[j].id, float(iou[i, j]), a[i].bbox_max[2] - a[i].bbox_min[2],
                 b[j].bbox_max[2] - b[j].bbox_min[2])
           for i, j in zip(rows, cols, strict=True) if iou[i, j] >= min_iou]
    return sorted(out, key=lambda m: m.before)


def height_loss_in_footprints(before, xyz: np.ndarray, *, area_class: str = "building", stray: int = 5,
                              inset: float = 0.5, min_points: int = 20) -> dict[int, float]:
    """How much of its height each earlier object lost, read from the points of a later scan.

    Parameters
    ----------
    before : SemanticModel
        The earlier scan's model.
    xyz : (n, 3) array
        The later scan's points, in the model's (world) coordinates.
    area_class : str, optional
        The class of the objects measured.
    stray : int, optional
        The height the points reach is that of the ``stray``-th highest, so that a few stray points above
        do not count; the earlier height is its box's, the highest points' too.
    inset : float, optional
        Metres the footprint is shrunk by, so that a neighbour's wall at the edge is left out.
    min_points : int, optional
        Fewer points inside a footprint tell nothing (the later scan did not see it): no entry.

    Returns
    -------
    loss : dict
        Object id to the fraction of its height lost, from 0 (still as high) to 1 (razed).

    Examples
    --------
    >>> from extractors.model import SemanticModel, SemanticObject
    >>> tower = SemanticObject(id=3, area_class="building", bbox_min=[0, 0, 0], bbox_max=[10, 10, 12], points=900,
    ...                        centroid=[5, 5, 6])
    >>> rng = np.random.default_rng(0)
    >>> rubble = np.c_[rng.uniform(0, 10, (500, 2)), rng.uniform(0, 3, 500)]
    >>> {k: round(v, 2) for k, v in height_loss_in_footprints(SemanticModel("monday", [tower]), rubble).items()}
    {3: 0.75}
    """
    xyz = np.asarray(xyz, dtype=float)
    out = {}
    for o in before.objects:
        if o.area_class != area_class:
            continue
        lo, hi = np.asarray(o.bbox_min, float), np.asarray(o.bbox_max, float)
        height = hi[2] - lo[2]
        inside = ((xyz[:, 0] > lo[0] + inset) & (xyz[:, 0] < hi[0] - inset) & (xyz[:, 1] > lo[1] + inset)
                  & (xyz[:, 1] < hi[1] - inset) & (xyz[:, 2] > lo[2]))
        if height <= 0 or inside.sum() < min_points:
            continue
        z = xyz[inside, 2]
        reach = float(np.partition(z, len(z) - min(stray, len(z)))[len(z) - min(stray, len(z))]) - lo[2]
        out[o.id] = float(max(0.0, min(1.0, 1.0 - reach / height)))
    return out


__all__ = ["Match", "footprint_iou", "height_loss", "height_loss_in_footprints", "match_objects"]

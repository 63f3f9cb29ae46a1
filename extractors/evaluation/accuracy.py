"""Accuracy measures for the extraction: per-class scores, instance matching, ground filter errors.

Shared by the tests and ``bench/extract.py``, so both report the same numbers.
"""

from __future__ import annotations

import numpy as np

from ..pointcloud import AREA_CODES


def class_scores(truth: np.ndarray, pred: np.ndarray, classes: dict | None = None) -> dict:
    """Overall accuracy and, per class, precision, recall, IoU and support.

    Parameters
    ----------
    truth, pred : (n,) int arrays
        The true and the predicted class code of each point.
    classes : dict, optional
        Class name -> code; the paper's four area classes by their ASPRS
        codes (:data:`~extractors.pointcloud.AREA_CODES`) by default.

    Returns
    -------
    scores : dict
        ``overall_accuracy`` (the fraction of points right), ``points``, and
        for each class name ``{"precision", "recall", "iou", "support"}``
        (support: the points truly of the class; a score without any point
        to count is 0).

    Examples
    --------
    >>> s = class_scores(np.array([2, 2, 6, 6]), np.array([2, 6, 6, 6]), {"ground": 2, "building": 6})
    >>> s["overall_accuracy"], s["ground"]["recall"], round(s["building"]["precision"], 3), s["building"]["iou"]
    (0.75, 0.5, 0.667, 0.6666666666666666)
    """
    classes = classes or AREA_CODES
    truth = np.asarray(truth)
    pred = np.asarray(pred)
    out = {"overall_accuracy": float((truth == pred).mean()) if len(truth) else 0.0, "points": int(len(truth))}
    for name, code in classes.items():
        tp = int(((pred == code) & (truth == code)).sum())
        fp = int(((pred == code) & (truth != code)).sum())
        fn = int(((pred != code) & (truth == code)).sum())
        out[name] = {"precision": tp / (tp + fp) if tp + fp else 0.0, "recall": tp / (tp + fn) if tp + fn else 0.0,
                     "iou": tp / (tp + fp + fn) if tp + fp + fn else 0.0, "support": tp + fn}
    return out


def best_iou(truth_instance: np.ndarray, labels: np.ndarray, instances) -> dict:
    """For each ground-truth instance, the best point IoU with any segment.

    Parameters
    ----------
    truth_instance : (n,) int array
        The true instance of each point.
    labels : (n,) int array
        The segment of each point; -1 for none.
    instances : iterable of int
        The instances to match; those without a point are left out.

    Returns
    -------
    iou : dict
        Instance -> the largest ``|instance & segment| / |instance | segment|``
        over the segments (0.0 when none of its points is in a segment).

    Examples
    --------
    >>> truth = np.array([7, 7, 7, 7, 8, 8])
    >>> labels = np.array([0, 0, 0, 1, -1, -1])
    >>> best_iou(truth, labels, [7, 8, 9])
    {7: 0.75, 8: 0.0}
    """
    truth_instance = np.asarray(truth_instance)
    labels = np.asarray(labels)
    seg_size = np.bincount(labels[labels >= 0]) if (labels >= 0).any() else np.zeros(0, int)
    out = {}
    for inst in instances:
        m = truth_instance == inst
        n = int(m.sum())
        if n == 0:
            continue
        lab = labels[m]
        lab = lab[lab >= 0]
        if len(lab) == 0:
            out[int(inst)] = 0.0
            continue
        ids, inter = np.unique(lab, return_counts=True)
        iou = inter / (n + seg_size[ids] - inter)
        out[int(inst)] = float(iou.max())
    return out


def ground_errors(truth_ground: np.ndarray, pred_ground: np.ndarray) -> dict:
    """The ISPRS filter-test errors: type I (ground rejected), type II (objects accepted), total.

    Parameters
    ----------
    truth_ground, pred_ground : (n,) bool arrays
        Whether each point is ground, truly and as predicted.

    Returns
    -------
    errors : dict
        ``type_i`` (the fraction of the ground points rejected), ``type_ii``
        (the fraction of the other points accepted as ground), ``total`` (the
        fraction of points wrong) and ``points``.

    Examples
    --------
    >>> truth = np.array([True, True, True, True, False, False])
    >>> pred = np.array([True, True, True, False, True, False])
    >>> e = ground_errors(truth, pred)
    >>> e["type_i"], e["type_ii"], round(e["total"], 3), e["points"]
    (0.25, 0.5, 0.333, 6)
    """
    t = np.asarray(truth_ground, bool)
    p = np.asarray(pred_ground, bool)
    return {
        "type_i": float((t & ~p).sum() / max(t.sum(), 1)),
        "type_ii": float((~t & p).sum() / max((~t).sum(), 1)),
        "total": float((t != p).mean()),
        "points": int(len(t)),
    }


def reference_mask(cloud_world: np.ndarray, reference_world: np.ndarray, decimals: int = 2) -> np.ndarray:
    """Which points of a cloud also appear in a reference cloud.

    Parameters
    ----------
    cloud_world, reference_world : (n, 3), (m, 3) float arrays
        World coordinates of the cloud and of the reference (a subset of it,
        such as the ISPRS reference ground).
    decimals : int, optional
        Coordinates are compared rounded to ``10 ** -decimals`` (1 cm).

    Returns
    -------
    mask : (n,) bool array
        True for the cloud's points found in the reference.

    Examples
    --------
    >>> cloud = np.array([[0.0, 0, 0], [1, 1, 1], [2, 2, 2]])
    >>> reference_mask(cloud, np.array([[2.001, 2, 2], [5, 5, 5]]))
    array([False, False,  True])
    """
    qa = np.round(np.asarray(cloud_world) * 10 ** decimals).astype(np.int64)
    qb = np.round(np.asarray(reference_world) * 10 ** decimals).astype(np.int64)
    _, inverse = np.unique(np.vstack([qa, qb]), axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    in_reference = np.zeros(int(inverse.max()) + 1 if len(inverse) else 0, dtype=bool)
    in_reference[inverse[len(qa):]] = True
    return in_reference[inverse[: len(qa)]]


# The paper's damage levels and the state one scan's geometry can tell for each (extractors.damage).
STATE_OF_LEVEL = {"none": "intact", "light": "intact", "medium": "damaged", "heavy": "damaged",
                  "collapsed": "collapsed"}


def damage_confusion(truth: list[tuple], objects, min_iou: float = 0.5) -> dict:
    """Damage estimates against the true levels, on the buildings matched one to one by footprint.

    Parameters
    ----------
    truth : list of (bbox_min, bbox_max, level)
        The true buildings: their boxes and damage levels (keys of :data:`STATE_OF_LEVEL`).
    objects : list of SemanticObject
        The extraction's objects; buildings are paired with the true ones by footprint IoU (at least
        ``min_iou``, the total largest).
    min_iou : float, optional

    Returns
    -------
    confusion : dict
        ``{(level, estimate): count}`` over the matched buildings, the estimate a state or "none"; and
        ``matched``, ``right`` (the estimate is the level's state) and ``truth`` (buildings in the truth).

    Examples
    --------
    >>> from extractors.model import SemanticObject
    >>> objs = [SemanticObject(id=0, area_class="building", bbox_min=[0, 0, 0], bbox_max=[10, 8, 3], points=900,
    ...                        centroid=[5, 4, 1], damage={"state": "collapsed", "wall_share": 0.3, "roofline": 0.7})]
    >>> c = damage_confusion([([0.5, 0, 0], [10, 8, 9], "collapsed"), ([40, 0, 0], [50, 8, 9], "none")], objs)
    >>> c["counts"], c["matched"], c["right"], c["truth"]
    ({('collapsed', 'collapsed'): 1}, 1, 1, 2)
    """
    from scipy.optimize import linear_sum_assignment

    from ..change import footprint_iou

    buildings = [o for o in objects if o.area_class == "building"]
    counts: dict[tuple[str, str], int] = {}
    right = 0
    if truth and buildings:
        iou = footprint_iou(np.array([t[0] for t in truth]), np.array([t[1] for t in truth]),
                            np.array([o.bbox_min for o in buildings]), np.array([o.bbox_max for o in buildings]))
        for r, c in zip(*linear_sum_assignment(-iou), strict=True):
            if iou[r, c] < min_iou:
                continue
            level = truth[r][2]
            estimate = buildings[c].damage["state"] if buildings[c].damage else "none"
            counts[(level, estimate)] = counts.get((level, estimate), 0) + 1
            right += estimate == STATE_OF_LEVEL[level]
    return {"counts": counts, "matched": sum(counts.values()), "right": right, "truth": len(truth)}


def kind_scores(truth_instance: np.ndarray, truth_kind: dict, labels: np.ndarray, kinds, min_points: int = 50) -> dict:
    """Per object kind: precision and recall of the kinds named by :func:`~extractors.kinds.object_kinds`.

    A true object is found as kind K when the segment holding most of its points is named K and
    holds it by IoU at least 0.5. A segment named K is right when most of its points belong to a
    true object of kind K.

    Parameters
    ----------
    truth_instance : (n,) int array
        The true instance of each point.
    truth_kind : dict
        Instance -> its true kind ("tree", "vehicle", ...).
    labels : (n,) int array
        The segment of each point; -1 for none.
    kinds : (m,) sequence of str
        Each segment's kind.
    min_points : int
        True objects with fewer points are too little seen to count.

    Returns
    -------
    scores : dict
        Kind -> ``{"precision", "recall", "objects", "named"}`` (true objects counted, segments named so).

    Examples
    --------
    >>> inst = np.array([1, 1, 1, 2, 2, 2])
    >>> s = kind_scores(inst, {1: "tree", 2: "bush"}, np.array([0, 0, 0, 1, 1, -1]), ["tree", "tree"], min_points=1)
    >>> s["tree"], s["bush"]["recall"]
    ({'precision': 0.5, 'recall': 1.0, 'objects': 1, 'named': 2}, 0.0)
    """
    truth_instance = np.asarray(truth_instance)
    labels = np.asarray(labels)
    kinds = np.asarray(kinds, dtype=object)
    seg = labels >= 0
    pairs, counts = np.unique(np.c_[truth_instance[seg], labels[seg]], axis=0, return_counts=True)
    inst_size = dict(zip(*np.unique(truth_instance, return_counts=True), strict=True))
    seg_size = np.bincount(labels[seg], minlength=len(kinds))
    found = {}      # instance -> kind of its segment, when that segment holds it
    best = {}
    for (i, s), c in zip(pairs, counts, strict=True):
        if c > best.get(i, (0, -1))[0]:
            best[i] = (c, s)
    for i, (c, s) in best.items():
        if c / (inst_size[i] + seg_size[s] - c) >= 0.5:
            found[i] = kinds[s]
    # each segment's majority instance
    owner = {}
    for (i, s), c in zip(pairs, counts, strict=True):
        if c > owner.get(s, (0, -1))[0]:
            owner[s] = (c, i)
    out = {}
    for k in sorted(set(truth_kind.values()) | set(kinds.tolist())):
        objects = [i for i, kk in truth_kind.items() if kk == k and inst_size.get(i, 0) >= min_points]
        named = np.flatnonzero(kinds == k)
        right = sum(truth_kind.get(owner[s][1]) == k for s in named if s in owner)
        out[k] = {"precision": right / len(named) if len(named) else 0.0,
                  "recall": sum(found.get(i) == k for i in objects) / len(objects) if objects else 0.0,
                  "objects": len(objects), "named": int(len(named))}
    return out

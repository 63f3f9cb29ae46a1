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

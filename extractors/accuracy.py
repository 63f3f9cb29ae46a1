"""Accuracy measures for the extraction: per-class scores, instance matching, ground filter errors.

Shared by the tests and ``bench/extract.py``, so both report the same numbers.
"""

from __future__ import annotations

import numpy as np

from .pointcloud import AREA_CODES


def class_scores(truth: np.ndarray, pred: np.ndarray, classes: dict | None = None) -> dict:
    """Overall accuracy and, per class, precision, recall, IoU and support (ASPRS codes)."""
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
    """For each ground-truth instance, the best point IoU with any segment (labels -1: no segment)."""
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
    """The ISPRS filter-test errors: type I (ground rejected), type II (objects accepted), total."""
    t = np.asarray(truth_ground, bool)
    p = np.asarray(pred_ground, bool)
    return {
        "type_i": float((t & ~p).sum() / max(t.sum(), 1)),
        "type_ii": float((~t & p).sum() / max((~t).sum(), 1)),
        "total": float((t != p).mean()),
        "points": int(len(t)),
    }


def reference_mask(cloud_world: np.ndarray, reference_world: np.ndarray, decimals: int = 2) -> np.ndarray:
    """Which points of a cloud also appear in a reference cloud (world coordinates, rounded to 10^-decimals)."""
    qa = np.round(np.asarray(cloud_world) * 10 ** decimals).astype(np.int64)
    qb = np.round(np.asarray(reference_world) * 10 ** decimals).astype(np.int64)
    _, inverse = np.unique(np.vstack([qa, qb]), axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    in_reference = np.zeros(int(inverse.max()) + 1 if len(inverse) else 0, dtype=bool)
    in_reference[inverse[len(qa):]] = True
    return in_reference[inverse[: len(qa)]]

"""The labelled real scans of ``../shared/data`` and how each one's labels score an extraction.

Each scan's reference names, for every class it can be scored on, the codes
that mean that class in the file: ASPRS classes in the LAS/LAZ files, 0 (bare
earth) and 1 (object) in the ISPRS filter test. Points whose reference code
is in no class (unclassified, noise, water) are not scored. A point the
pipeline drops counts as wrong. Shared by the tests and ``bench/real_scans.py``,
so both report the same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..pointcloud import ASPRS_BUILDING, ASPRS_GROUND, ASPRS_VEGETATION, PointCloud
from .accuracy import ground_errors

# the predicted codes that count as each reference class; "object" is whatever is kept and not ground
PREDICTED = {"ground": (ASPRS_GROUND,), "building": (ASPRS_BUILDING,), "vegetation": (ASPRS_VEGETATION,)}
VEGETATION_CODES = (3, 4, 5)    # ASPRS low, medium and high vegetation


@dataclass(frozen=True)
class LabelledScan:
    """A real scan and what its labels say.

    Attributes
    ----------
    file : str
        The file's name in the data folder.
    classes : dict
        Class name -> the reference codes of that class.
    label : str
        Where the reference codes are: "classification" (the LAS classes) or "label" (a text file's
        label column, ``cloud.extra["label"]``).
    about : str
        The scan in a few words, as the tables print it.
    """

    file: str
    classes: dict
    label: str = "classification"
    about: str = ""

    def reference(self, cloud: PointCloud) -> np.ndarray:
        """The reference code of each point."""
        codes = cloud.classification if self.label == "classification" else cloud.extra.get(self.label)
        if codes is None:
            raise ValueError(f"{self.file}: the cloud holds no {self.label!r} to score against")
        return np.asarray(codes).astype(np.int64)


FULL = {"ground": (2,), "building": (6,), "vegetation": VEGETATION_CODES}
ISPRS = {"ground": (0,), "object": (1,)}
LABELLED_SCANS = (
    LabelledScan("sample_c.las", FULL, about="PDAL sample, built-up"),
    LabelledScan("ign_lidarhd_77055_627760.laz", FULL, about="IGN LiDAR HD, France, 24 pts/m2, RGB + NIR"),
    LabelledScan("ign_st_barth_100m.laz", FULL, about="IGN, Saint-Barthelemy, 25 pts/m2"),
    # AHN3 has no vegetation class: its trees are unclassified, and not scored
    LabelledScan("ahn3_delft_cropped.laz", {"ground": (2,), "building": (6,)}, about="AHN3, Delft"),
    # Autzen's unclassified points are not all objects (SMRF calls three in four of them ground): only
    # the recall of its ground is scored
    LabelledScan("autzen_trim.laz", {"ground": (2,)}, about="Autzen, Oregon, feet"),
    LabelledScan("isprs_samp11.txt", ISPRS, label="label", about="ISPRS 11, steep built-up slope"),
    LabelledScan("isprs_samp12.txt", ISPRS, label="label", about="ISPRS 12, urban"),
    LabelledScan("isprs_samp54.txt", ISPRS, label="label", about="ISPRS 54, built-up, sparse"),
)
SCANS = {s.file: s for s in LABELLED_SCANS}


def score_scan(scan: LabelledScan, cloud: PointCloud, keep: np.ndarray, codes: np.ndarray) -> dict:
    """Overall accuracy and per-class recall and precision of an extraction against a scan's labels.

    Parameters
    ----------
    scan : LabelledScan
        The scan's reference classes.
    cloud : PointCloud
        The cloud as read, with its reference codes.
    keep : (n,) bool array
        The points the pipeline kept (``Extraction.keep``).
    codes : (n_kept,) int array
        The ASPRS class the pipeline gave each kept point.

    Returns
    -------
    scores : dict
        ``overall_accuracy`` over the scored points, ``points`` scored, ``dropped`` (scored points the
        pipeline dropped, counted wrong), per class ``{"recall", "precision", "support"}``, and, when
        the scan is scored on ground, ``ground_error`` (type I, type II and total, as the ISPRS filter
        test counts them, over every point).

    Examples
    --------
    >>> scan = LabelledScan("t.las", {"ground": (2,), "vegetation": (3, 4, 5)})
    >>> cloud = PointCloud(np.zeros((5, 3)), classification=np.array([2, 2, 3, 5, 7], np.uint8))
    >>> s = score_scan(scan, cloud, np.array([True, True, True, False, True]), np.array([2, 5, 5, 1]))
    >>> s["overall_accuracy"], s["points"], s["dropped"], s["ground"]["recall"], s["vegetation"]["precision"]
    (0.5, 4, 1, 0.5, 0.5)
    """
    ref = scan.reference(cloud)
    pred = np.full(len(cloud), -1, dtype=np.int64)
    pred[np.asarray(keep, bool)] = np.asarray(codes)
    names = list(scan.classes)
    truth_k = np.full(len(cloud), -1, dtype=np.int64)
    for k, name in enumerate(names):
        truth_k[np.isin(ref, scan.classes[name])] = k
    pred_k = np.full(len(cloud), -2, dtype=np.int64)     # dropped: matches no class
    for k, name in enumerate(names):
        if name in PREDICTED:
            pred_k[np.isin(pred, PREDICTED[name])] = k
    if "object" in scan.classes:
        pred_k[(pred >= 0) & (pred != ASPRS_GROUND)] = names.index("object")
    scored = truth_k >= 0
    t, p = truth_k[scored], pred_k[scored]
    out = {"overall_accuracy": float((t == p).mean()) if len(t) else 0.0, "points": int(scored.sum()),
           "dropped": int((scored & (pred < 0)).sum())}
    for k, name in enumerate(names):
        tp = int(((t == k) & (p == k)).sum())
        support = int((t == k).sum())
        predicted = int((p == k).sum())
        out[name] = {"recall": tp / support if support else 0.0, "precision": tp / predicted if predicted else 0.0,
                     "support": support}
    if "ground" in scan.classes:
        out["ground_error"] = ground_errors(truth_k == names.index("ground"), pred == ASPRS_GROUND)
    return out


def read_scan(scan: LabelledScan, folder: Path) -> PointCloud:
    """The scan's cloud, read as ``sss extract`` reads it."""
    from ..io import read_cloud

    return read_cloud(Path(folder) / scan.file)

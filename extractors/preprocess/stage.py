"""The preprocessing stage: radius filter, PCA normals, and dropping the points without a normal."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..grid import gather_rows
from ..params import PreprocessParams
from .normals import estimate_normals
from .radius_filter import radius_filter


@dataclass
class PreprocessResult:
    """What :func:`preprocess` kept, with its normals, and a record of what it did.

    Attributes
    ----------
    keep : (n_input,) bool array
        The points that survived both filters.
    normals : (n_kept, 3) float32 array
        Unit normals of the kept points.
    curvature : (n_kept,) float32 array
        Their ``lambda_min / sum(lambda)``.
    planarity : (n_kept,) float32 array
        Their ``(lambda_mid - lambda_min) / lambda_max``.
    params : PreprocessParams
        The parameters used.
    stats : dict
        Point counts after each step, and the seconds each took.
    """

    keep: np.ndarray
    normals: np.ndarray
    curvature: np.ndarray
    planarity: np.ndarray
    params: PreprocessParams
    stats: dict = field(default_factory=dict)

    def kept_cloud(self, cloud):
        """The points of ``cloud`` that survived, with their normals, curvature and planarity."""
        kept = cloud.subset(self.keep)
        kept.normals = self.normals
        kept.extra = {**kept.extra, "curvature": self.curvature, "planarity": self.planarity}
        return kept


def preprocess(xyz: np.ndarray, params: PreprocessParams | None = None, *, origins=None,
               scanner_index=None) -> PreprocessResult:
    """Radius filter, PCA normals, then drop the points without a normal (the paper's two filtration steps).

    Parameters
    ----------
    xyz : (n, 3) float array
        Point coordinates in metres.
    params : PreprocessParams, optional
        Radii and neighbour counts of both steps (SSS's defaults when omitted).
    origins : (s, 3) float array, optional
        Scanner positions, in the frame of ``xyz``: normals point toward their
        point's scanner, else upward.
    scanner_index : (n,) int array, optional
        Each point's row in ``origins``.

    Returns
    -------
    result : PreprocessResult
        The mask of kept points, their normals, curvature and planarity, and statistics.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> plane = np.c_[rng.uniform(0, 2, (2000, 2)), np.zeros(2000)]
    >>> r = preprocess(np.vstack([plane, [[9.0, 9, 9]]]))
    >>> bool(r.keep[:2000].all()), bool(r.keep[2000]), r.normals.shape
    (True, False, (2000, 3))
    >>> r.stats["after_radius_filter"], r.stats["kept_points"]
    (2000, 2000)
    """
    params = params or PreprocessParams()
    xyz = np.asarray(xyz, dtype=np.float64)
    t0 = time.perf_counter()
    keep1 = radius_filter(xyz, radius=params.filter_radius, min_neighbours=params.min_neighbours)
    t1 = time.perf_counter()
    idx = np.flatnonzero(keep1)
    sub_scanner = None if scanner_index is None else np.asarray(scanner_index)[idx]
    nrm = estimate_normals(gather_rows(xyz, idx), radius=params.normal_radius, max_neighbours=params.normal_neighbours,
                           min_neighbours=params.min_normal_neighbours, degenerate_ratio=params.degenerate_ratio,
                           origins=origins, scanner_index=sub_scanner)
    t2 = time.perf_counter()
    keep = np.zeros(len(xyz), dtype=bool)
    keep[idx[nrm.valid]] = True
    stats = {
        "input_points": int(len(xyz)),
        "after_radius_filter": int(keep1.sum()),
        "without_normal": int((~nrm.valid).sum()),
        "kept_points": int(keep.sum()),
        "radius_filter_seconds": round(t1 - t0, 3),
        "normals_seconds": round(t2 - t1, 3),
    }
    v = nrm.valid
    return PreprocessResult(keep, nrm.normals[v], nrm.curvature[v], nrm.planarity[v], params, stats)

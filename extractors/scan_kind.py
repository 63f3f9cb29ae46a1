"""Which kind of scan a cloud is, terrestrial or airborne, and the cell sizes its point spacing needs.

``--profile auto`` looks at the cloud before the pipeline runs:

- scanner positions recorded with the points (E57 poses, SSS's own LAS): a
  terrestrial scan;
- pulses that returned more than once (a return number below the number of
  returns, light through foliage): an airborne scan;
- otherwise the share of points on vertical surfaces: a scanner on the
  ground sees walls (18 to 44 % of the points of the scans measured), one in
  the air sees roofs and ground (at most 11 %).

An airborne scan's area cells then follow its density: a roof's column of
cells holds twice ``min_cell_points`` points, and never less than 3 m across.
A terrestrial scan keeps the paper's 0.3 m radii unless its points are
sparser: then the radius filter and the normals reach as far as 99 % of the
points have their ``min_neighbours`` neighbours (``filter_reach_m``), so that
the far parts of the scan are neither dropped nor left without normals, and
the ground growth's voxels are half that reach. The neighbourhoods are measured
on a sample of the points, in at most about a million of them, so the choice
costs under a second whatever the size of the cloud.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from .params import AreaParams, PreprocessParams
from .pointcloud import PointCloud

SAMPLE = 4000                # points whose neighbourhoods are measured
NEIGHBOURS = 16              # the neighbourhood of a sampled point (itself included)
TREE_POINTS = 1_000_000      # at most about this many points go into the kd-tree
VERTICAL_NZ = 0.3            # |n_z| below this: a point on a vertical surface
TERRESTRIAL_VERTICAL = 0.15  # a larger share of vertical points: seen from the ground
LATER_RETURNS = 0.01         # a larger share of points with later returns: seen from the air
AIRBORNE_MIN_CELL = 3.0      # m: the smallest area cell an airborne scan gets
AIRBORNE_RADIUS = 3.0        # m: the airborne profile's filter radius, the smallest it gets
RADIUS_SPACINGS = 3.0        # the filter radius reaches this many times the spacing
NORMAL_POINTS = 170          # an airborne scan's normal disk holds about this many points
MIN_NORMAL_RADIUS = 1.0      # m
CELL_POINTS = 2              # an airborne roof column of cells holds this many times min_cell_points
FILTER_NEIGHBOURS = PreprocessParams().min_neighbours   # filter_reach_m is the distance to this many
REACH_SHARE = 99.0           # % of the points that have FILTER_NEIGHBOURS within a terrestrial scan's radii


@dataclass(frozen=True)
class ScanKind:
    """What ``--profile auto`` found in a cloud and chose.

    Attributes
    ----------
    profile : str
        "terrestrial" or "airborne".
    reasons : list of str
        Why, in words, first the deciding one.
    measures : dict
        ``spacing_m`` (median distance to the nearest point), ``spacing_spread`` (its 90th over its
        10th percentile: a terrestrial scan thins out with range), ``filter_reach_m`` (the distance
        within which ``REACH_SHARE`` % of the points have ``FILTER_NEIGHBOURS`` others),
        ``points_per_m2`` (per occupied square metre of the plan), ``vertical_share``,
        ``later_return_share`` (None without returns) and ``scanner_origins``.
    overrides : dict
        The parameters derived from the measures, ``{"group.name": value}``, applied on top of the
        profile.
    """

    profile: str
    reasons: list = field(default_factory=list)
    measures: dict = field(default_factory=dict)
    overrides: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """As the model's statistics save it (``model.stats["profile"]``)."""
        return {"chosen": "auto", **asdict(self)}

    def text(self) -> str:
        """One line for the command line."""
        return choice_text(self.to_dict())


def choice_text(choice: dict) -> str:
    """A choice of profile as ``params_for`` records it, in one line.

    Examples
    --------
    >>> choice_text({"chosen": "terrestrial", "profile": "terrestrial"})
    'profile terrestrial (as asked)'
    """
    if choice.get("chosen") != "auto":
        return f"profile {choice['profile']} (as asked)"
    derived = ", ".join(f"{k} {v:g}" for k, v in choice.get("overrides", {}).items())
    return (f"profile auto: {choice['profile']}, since " + "; ".join(choice["reasons"])
            + (f" (from the density: {derived})" if derived else ""))


def measure_scan(cloud: PointCloud, *, sample: int = SAMPLE, seed: int = 0) -> dict:
    """The measures :func:`scan_kind` decides on (see :class:`ScanKind`), from a sample of the points.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> roof = PointCloud(np.c_[rng.uniform(0, 40, (16000, 2)), rng.normal(0, 0.01, 16000)])
    >>> m = measure_scan(roof)
    >>> round(m["points_per_m2"]), m["vertical_share"], m["later_return_share"]
    (10, 0.0, None)
    """
    from scipy.spatial import cKDTree

    xyz = cloud.xyz
    n = len(xyz)
    if n < NEIGHBOURS:
        raise ValueError(f"{n} points are too few to tell the kind of scan; give --profile terrestrial or airborne")
    # a cloud of more than a million points is measured on every k-th of them: k times sparser, its
    # spacing about sqrt(k) times wider over a surface, which is divided out; the kd-tree costs what 1M
    # points do
    step = max(1, n // TREE_POINTS)
    thinned = xyz[::step]
    rng = np.random.default_rng(seed)
    idx = rng.choice(len(thinned), min(sample, len(thinned)), replace=False)
    dist, nb = cKDTree(thinned).query(thinned[idx], NEIGHBOURS)
    nearest = dist[:, 1] / math.sqrt(step)
    reach = np.percentile(dist[:, FILTER_NEIGHBOURS], REACH_SHARE) / math.sqrt(step)
    centred = thinned[nb] - thinned[nb].mean(axis=1, keepdims=True)
    _, vectors = np.linalg.eigh(np.einsum("nki,nkj->nij", centred, centred))
    nz = np.abs(vectors[:, 2, 0])     # the smallest eigenvalue's vector: the normal
    columns = _occupied_square_metres(xyz)
    later = cloud.later_returns()
    lo, hi = np.percentile(nearest, [10, 90])
    return {
        "spacing_m": round(float(np.median(nearest)), 4),
        "spacing_spread": round(float(hi / max(lo, 1e-6)), 2),
        "filter_reach_m": round(float(reach), 4),
        "points_per_m2": round(n / max(columns, 1), 2),
        "vertical_share": round(float((nz < VERTICAL_NZ).mean()), 3),
        "later_return_share": None if later is None else round(float(later.mean()), 3),
        "scanner_origins": 0 if cloud.scanner_origins is None else int(len(cloud.scanner_origins)),
    }


def _half_metres(v: float) -> float:
    return math.ceil(v * 2) / 2     # so that the record reads plainly


def _occupied_square_metres(xyz: np.ndarray) -> int:
    """How many 1 m squares of the plan hold a point (one integer per square: a 1D count, not a
    sort of rows)."""
    ij = np.floor(xyz[:, :2]).astype(np.int64)
    ij -= ij.min(axis=0)
    rows = int(ij[:, 1].max()) + 1
    key = ij[:, 0] * rows + ij[:, 1]
    squares = (int(ij[:, 0].max()) + 1) * rows
    if squares <= 50_000_000:
        return int(np.count_nonzero(np.bincount(key, minlength=squares)))
    return len(np.unique(key))


def airborne_overrides(measures: dict, min_cell_points: int = 30) -> dict:
    """The cells and radii an airborne scan of this density needs.

    A roof's column of area cells holds ``CELL_POINTS * min_cell_points`` points, and is never under
    3 m across. The radius filter reaches ``RADIUS_SPACINGS`` times the spacing and never less than
    the profile's 3 m: a scan with points 2 m apart would otherwise lose its lone points, which are
    most of it. The normals' disk holds about ``NORMAL_POINTS`` points (to the half metre, at least
    1 m): on a dense scan a 3 m disk spans a small roof's ridge and edges, which then look as
    curved as a crown.

    Examples
    --------
    >>> airborne_overrides({"points_per_m2": 24.0, "spacing_m": 0.14})
    {'area.cell': 3.0, 'area.cell_height': 3.0, 'preprocess.normal_radius': 1.5}
    >>> airborne_overrides({"points_per_m2": 1.0, "spacing_m": 2.04})
    {'area.cell': 8.0, 'area.cell_height': 8.0, 'preprocess.normal_radius': 7.5, 'preprocess.filter_radius': 6.5}
    """
    cell = _half_metres(max(AIRBORNE_MIN_CELL, math.sqrt(CELL_POINTS * min_cell_points
                                                         / max(measures["points_per_m2"], 1e-6))))
    normal = math.sqrt(NORMAL_POINTS / (math.pi * max(measures["points_per_m2"], 1e-6)))
    out = {"area.cell": cell, "area.cell_height": cell,
           "preprocess.normal_radius": max(MIN_NORMAL_RADIUS, round(2 * normal) / 2)}
    radius = _half_metres(RADIUS_SPACINGS * measures["spacing_m"])
    if radius > AIRBORNE_RADIUS:
        out["preprocess.filter_radius"] = radius
    return out


def terrestrial_overrides(measures: dict) -> dict:
    """The radii a terrestrial scan this sparse needs: the paper's (``PreprocessParams``), or the filter's reach.

    With the paper's 0.3 m, the radius filter drops the points of a sparse scan's far parts, and their
    normals find too few neighbours. The radii reach ``filter_reach_m``, rounded up to 5 cm, when that
    is farther; the ground growth's voxels are then at least half of it, and its link at least all of
    it, so that the voxels of a sparse ground still touch.

    Examples
    --------
    >>> terrestrial_overrides({"filter_reach_m": 0.21})
    {}
    >>> terrestrial_overrides({"filter_reach_m": 0.93})  # doctest: +NORMALIZE_WHITESPACE
    {'preprocess.filter_radius': 0.95, 'preprocess.normal_radius': 0.95, 'area.ground_voxel': 0.475,
     'area.ground_link': 0.95}
    """
    reach = measures.get("filter_reach_m")
    paper, area = PreprocessParams(), AreaParams()
    if reach is None or reach <= max(paper.filter_radius, paper.normal_radius):
        return {}
    r = math.ceil(round(reach * 20, 6)) / 20
    return {"preprocess.filter_radius": r, "preprocess.normal_radius": r,
            "area.ground_voxel": max(area.ground_voxel, r / 2), "area.ground_link": max(area.ground_link, r)}


def scan_kind(cloud: PointCloud, *, sample: int = SAMPLE, seed: int = 0) -> ScanKind:
    """Terrestrial or airborne, why, and the derived parameters (see the module's rules).

    Parameters
    ----------
    cloud : PointCloud
        The cloud as read (local metres).
    sample : int
        Points whose neighbourhoods are measured.
    seed : int
        Seed of the sample.

    Returns
    -------
    kind : ScanKind

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> ground = np.c_[rng.uniform(0, 20, (6000, 2)), rng.normal(0, 0.01, 6000)]
    >>> wall = np.c_[np.full(4000, 10.0), rng.uniform(0, 20, 4000), rng.uniform(0, 8, 4000)]
    >>> scan_kind(PointCloud(np.vstack([ground, wall]))).profile
    'terrestrial'
    >>> scan_kind(PointCloud(ground)).profile
    'airborne'
    """
    m = measure_scan(cloud, sample=sample, seed=seed)
    reasons = []
    if m["scanner_origins"]:
        profile = "terrestrial"
        reasons.append(f"the file records {m['scanner_origins']} scanner position(s)")
    elif m["later_return_share"] is not None and m["later_return_share"] > LATER_RETURNS:
        profile = "airborne"
        reasons.append(f"{100 * m['later_return_share']:.0f} % of the points have later returns of their pulse "
                       "(light through foliage)")
    elif m["vertical_share"] >= TERRESTRIAL_VERTICAL:
        profile = "terrestrial"
        reasons.append(f"{100 * m['vertical_share']:.0f} % of the points lie on vertical surfaces (walls seen "
                       f"from the ground; {100 * TERRESTRIAL_VERTICAL:.0f} % or more)")
    else:
        profile = "airborne"
        reasons.append(f"only {100 * m['vertical_share']:.0f} % of the points lie on vertical surfaces (roofs and "
                       f"ground seen from above; under {100 * TERRESTRIAL_VERTICAL:.0f} %)")
    reasons.append(f"points {m['spacing_m']:.3f} m apart (spread {m['spacing_spread']:.1f}), "
                   f"{m['points_per_m2']:.1f} per m2 of plan")
    overrides = airborne_overrides(m) if profile == "airborne" else terrestrial_overrides(m)
    if profile == "terrestrial" and overrides:
        reasons.append(f"{REACH_SHARE:.0f} % of the points have {FILTER_NEIGHBOURS} others within "
                       f"{m['filter_reach_m']:.2f} m, farther than the paper's radii")
    return ScanKind(profile, reasons, m, overrides)

"""The extraction: the pipeline's stages run in order on one cloud, then the semantic model.

The stages (:data:`~extractors.pipeline.REGISTRY`: preprocess, space, area,
segment, damage) are functions of their own modules; this one runs them in order,
records the parameters, the pipeline and the timings, and builds the
:class:`SemanticModel`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .area import AreaResult
from .damage import DamageResult
from .model import SemanticModel, SemanticObject, SpaceCell
from .params import PROFILES, STAGES, ExtractParams
from .pipeline import REGISTRY, StageData, load_pipeline, pipeline_record
from .pointcloud import AREA_CODES, PointCloud
from .preprocess import PreprocessResult
from .segment import Segments
from .space import STATUS_NAMES, SpaceGrid
from .terrain import TerrainGrid

CODE_TO_CLASS = {code: name for name, code in AREA_CODES.items()}
__all__ = ["PROFILES", "PROFILE_CHOICES", "STAGES", "ExtractParams", "Extraction", "build_model", "extract",
           "params_for"]
# what --profile takes: a named profile, or "auto" (chosen from the cloud, extractors.scan_kind)
PROFILE_CHOICES = ("auto", *PROFILES)


@dataclass
class Extraction:
    """Everything the pipeline produced for one cloud."""

    model: SemanticModel
    keep: np.ndarray            # (n_input,) bool: points that survived preprocessing
    xyz: np.ndarray             # (n_kept, 3) local metres
    codes: np.ndarray           # (n_kept,) ASPRS code of each kept point
    segment_ids: np.ndarray     # (n_kept,) object id or -1
    normals: np.ndarray         # (n_kept, 3)
    prep: PreprocessResult
    space: SpaceGrid
    area: AreaResult
    segments: Segments
    params: ExtractParams
    damage: DamageResult | None = None

    def labelled_cloud(self, cloud: PointCloud) -> PointCloud:
        """The kept points of ``cloud`` with their ASPRS class, object (1-based; 0 for none) and normal."""
        kept = cloud.subset(self.keep)
        kept.classification = self.codes.astype(np.uint8)
        kept.instance = (self.segment_ids + 1).astype(np.uint32)
        kept.normals = self.normals
        return kept


def params_for(cloud: PointCloud, profile: str = "auto", base: ExtractParams | None = None,
               overrides: dict | None = None) -> tuple[ExtractParams, dict]:
    """The parameters for ``cloud``: ``base``, then the profile, then ``overrides``; each later one wins.

    Parameters
    ----------
    cloud : PointCloud
        The cloud as read; ``profile="auto"`` looks at it (:func:`~extractors.scan_kind.scan_kind`).
    profile : str
        "auto", "terrestrial" or "airborne".
    base : ExtractParams, optional
        The parameters to start from (a pipeline file's); the defaults by default.
    overrides : dict, optional
        ``{"group.name": value}``, applied last.

    Returns
    -------
    params : ExtractParams
    choice : dict
        The profile that ran and, for "auto", why and from which measures (``ScanKind.to_dict()``),
        as ``model.stats["profile"]`` saves it.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> roofs = PointCloud(np.c_[rng.uniform(0, 40, (16000, 2)), rng.normal(0, 0.01, 16000)])
    >>> p, choice = params_for(roofs, overrides={"segment.distance": 2.0})
    >>> choice["profile"], p.area.ground_method, p.area.cell, p.segment.distance
    ('airborne', 'surface', 3.0, 2.0)
    >>> params_for(roofs, "terrestrial")[1]
    {'chosen': 'terrestrial', 'profile': 'terrestrial'}
    """
    base = base or ExtractParams()
    if profile == "auto":
        from .scan_kind import scan_kind

        kind = scan_kind(cloud)
        params = base.with_profile(kind.profile).with_overrides(kind.overrides)
        choice = kind.to_dict()
    else:
        params = base.with_profile(profile)
        choice = {"chosen": profile, "profile": profile}
    return params.with_overrides(overrides or {}), choice


def extract(cloud: PointCloud, params=None, progress=None, profile: dict | None = None) -> Extraction:
    """Run the whole pipeline on a cloud: its stages in order, then the semantic model.

    Parameters
    ----------
    cloud : PointCloud
        The points, local metres; scanner origins, when the cloud has them,
        orient the normals and bound the space cells.
    params : ExtractParams or pipeline, optional
        The parameters of every stage, or anything
        :func:`~extractors.pipeline.load_pipeline` reads (a pipeline
        document, its path, a semantic model); the defaults by default.
    progress : callable, optional
        Called as ``progress(stage)`` when each stage of
        :data:`~extractors.params.STAGES` starts.
    profile : dict, optional
        The choice of profile behind ``params`` (:func:`params_for`), saved as
        ``model.stats["profile"]``.

    Returns
    -------
    extraction : Extraction
        The model (objects and space cells in world coordinates, the
        parameters, the pipeline and the statistics) and the per-point results.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> ground = PointCloud(np.c_[rng.uniform(0, 20, (20000, 2)), rng.normal(0, 0.005, 20000)])
    >>> ex = extract(ground)
    >>> ex.model.counts()["objects"], bool((ex.codes == AREA_CODES["ground"]).all())
    ({'ground': 1, 'building': 0, 'vegetation': 0, 'other': 0}, True)
    >>> [stage["stage"] for stage in ex.model.pipeline]
    ['preprocess', 'space', 'area', 'segment', 'damage', 'kinds', 'terrain']
    """
    if params is None:
        p = ExtractParams()
    else:
        p = params if isinstance(params, ExtractParams) else load_pipeline(params)
    cloud.validate()
    if len(cloud) == 0:
        raise ValueError("the point cloud is empty")
    data = StageData(cloud)
    timings = {}
    for stage in REGISTRY.values():
        t = _start(stage.name, progress)
        stage.run(data, getattr(p, stage.name))
        timings[stage.name] = time.perf_counter() - t
    t = _start("model", progress)
    model = build_model(cloud, data.segments, data.space, p, damage=data.damage, kinds=data.kinds,
                        terrain=data.terrain)
    timings["model"] = time.perf_counter() - t
    codes = data.segments.codes
    model.stats = {
        "input_points": int(len(cloud)),
        "kept_points": int(len(data.xyz)),
        "points_per_class": {name: int((codes == code).sum()) for name, code in AREA_CODES.items()},
        "preprocess": data.prep.stats,
        "area": data.area.stats,
        "space": data.space.tally(),
        "objects": len(model.objects),
        "terrain": None if data.terrain is None else {"cell": data.terrain.cell, "shape": list(data.terrain.shape),
                                                      **data.terrain.tally()},
        "seconds": {k: round(v, 3) for k, v in timings.items()},
    }
    if profile is not None:
        model.stats["profile"] = profile
    return Extraction(model, data.prep.keep, data.xyz, codes, data.segments.labels, data.prep.normals, data.prep,
                      data.space, data.area, data.segments, p, data.damage)


def _damage(damage: DamageResult | None, i: int) -> dict | None:
    """Object ``i``'s damage estimate as the model saves it, None when it has none."""
    state = None if damage is None else damage.state_name(i)
    if state is None:
        return None
    return {"state": state, "wall_share": round(float(damage.wall_share[i]), 3),
            "roofline": None if np.isnan(damage.roofline[i]) else round(float(damage.roofline[i]), 3)}


def _start(stage: str, progress) -> float:
    if progress is not None:
        progress(stage)
    return time.perf_counter()


def build_model(cloud: PointCloud, seg: Segments, space: SpaceGrid, params: ExtractParams,
                damage: DamageResult | None = None, kinds: np.ndarray | None = None,
                terrain: TerrainGrid | None = None) -> SemanticModel:
    """The semantic model, in world coordinates, from the segments and space cells.

    Parameters
    ----------
    cloud : PointCloud
        The input cloud: its offset, source, CRS and scanner origins.
    seg : Segments
        The segment stage's objects.
    space : SpaceGrid
        The space stage's cells.
    params : ExtractParams
        The parameters that ran, saved as ``params`` and as the pipeline record.
    damage : DamageResult, optional
        The damage stage's estimates, saved on the buildings that have one.
    kinds : (m,) array of str, optional
        The kinds stage's name of each object.
    terrain : TerrainGrid, optional
        The terrain stage's grid, saved as a CoverageJSON coverage in world coordinates.

    Returns
    -------
    model : SemanticModel
        Objects and cells with coordinates rounded to the millimetre (no ``stats`` yet).
    """
    off = np.asarray(cloud.offset, dtype=float)

    def w(v):
        return [round(float(x), 3) for x in (np.asarray(v) + off)]

    objects = []
    for i in range(len(seg)):
        objects.append(SemanticObject(
            id=i, area_class=CODE_TO_CLASS[int(seg.area_class[i])], bbox_min=w(seg.bbox_min[i]),
            bbox_max=w(seg.bbox_max[i]), points=int(seg.count[i]), centroid=w(seg.centroid[i]),
            obb_centre=w(seg.obb_centre[i]), obb_half=[round(float(x), 3) for x in seg.obb_half[i]],
            obb_yaw_deg=round(float(np.degrees(seg.obb_yaw[i])), 2), damage=_damage(damage, i),
            kind=None if kinds is None else str(kinds[i])))
    cells = []
    status = space.status
    for i, j, k in np.ndindex(status.shape):
        lo, hi = space.cell_bounds((i, j, k))
        cells.append(SpaceCell(index=[i, j, k], bbox_min=w(lo), bbox_max=w(hi),
                               status=STATUS_NAMES[int(status[i, j, k])], points=int(space.count[i, j, k]),
                               fill=round(float(space.fill[i, j, k]), 4)))
    origins = [] if cloud.scanner_origins is None else [w(o) for o in cloud.scanner_origins]
    return SemanticModel(source=cloud.source or "", objects=objects, space_cells=cells, params=params.to_dict(),
                         crs_wkt=cloud.crs_wkt, scanner_origins=origins, pipeline=pipeline_record(params),
                         terrain=None if terrain is None else terrain.coverage(offset=off))

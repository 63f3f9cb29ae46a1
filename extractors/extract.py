"""The extraction pipeline: read, filter, normals, space cells, area classes, segments, semantic model.

Each stage is a function of its own module; this one runs them in order,
records the parameters and timings, and builds the :class:`SemanticModel`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .area import AreaResult, classify_area
from .grid import gather_rows
from .model import SemanticModel, SemanticObject, SpaceCell
from .params import PROFILES, STAGES, ExtractParams
from .pointcloud import AREA_CODES, PointCloud
from .preprocess import PreprocessResult, preprocess
from .segment import Segments, segment
from .space import STATUS_NAMES, SpaceGrid, classify_space

CODE_TO_CLASS = {code: name for name, code in AREA_CODES.items()}
__all__ = ["PROFILES", "STAGES", "ExtractParams", "Extraction", "build_model", "extract"]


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

    def labelled_cloud(self, cloud: PointCloud) -> PointCloud:
        """The kept points of ``cloud`` with their ASPRS class, object (1-based; 0 for none) and normal."""
        kept = cloud.subset(self.keep)
        kept.classification = self.codes.astype(np.uint8)
        kept.instance = (self.segment_ids + 1).astype(np.uint32)
        kept.normals = self.normals
        return kept


def extract(cloud: PointCloud, params: ExtractParams | None = None, progress=None) -> Extraction:
    """Run the whole pipeline on a cloud.

    ``progress``, if given, is called as ``progress(stage)`` when each stage of
    :data:`STAGES` starts.
    """
    p = params or ExtractParams()
    cloud.validate()
    if len(cloud) == 0:
        raise ValueError("the point cloud is empty")
    timings = {}

    def stage(name):
        if progress is not None:
            progress(name)
        return time.perf_counter()

    t = stage("preprocess")
    prep = preprocess(cloud.xyz, p.preprocess, origins=cloud.scanner_origins, scanner_index=cloud.scanner_index)
    xyz = gather_rows(np.ascontiguousarray(cloud.xyz, dtype=np.float64), np.flatnonzero(prep.keep))
    if len(xyz) == 0:
        span = cloud.xyz.max(axis=0) - cloud.xyz.min(axis=0)
        raise ValueError(
            f"no point survived preprocessing: {len(cloud):,} points over {span[0]:.1f} x {span[1]:.1f} x "
            f"{span[2]:.1f} m are too sparse for a {p.preprocess.filter_radius} m radius filter. If the coordinates "
            f"are not metres, give the unit (--units); for an airborne scan use --profile airborne, or set "
            f"--preprocess-filter-radius and --preprocess-normal-radius")
    timings["preprocess"] = time.perf_counter() - t
    origins = cloud.scanner_origins
    t = stage("space")
    space = classify_space(cloud.xyz if p.space.points == "raw" else xyz, origins, p.space)
    timings["space"] = time.perf_counter() - t
    t = stage("area")
    area = classify_area(xyz, prep.normals, p.area, curvature=prep.curvature, planarity=prep.planarity)
    timings["area"] = time.perf_counter() - t
    t = stage("segment")
    seg = segment(xyz, area.codes, p.segment, heap=area.heap, rough=area.rough, origins=cloud.scanner_origins)
    codes = seg.codes
    timings["segment"] = time.perf_counter() - t
    t = stage("model")
    model = build_model(cloud, seg, space, p)
    timings["model"] = time.perf_counter() - t
    model.stats = {
        "input_points": int(len(cloud)),
        "kept_points": int(len(xyz)),
        "points_per_class": {name: int((codes == code).sum()) for name, code in AREA_CODES.items()},
        "preprocess": prep.stats,
        "area": area.stats,
        "space": space.tally(),
        "objects": len(model.objects),
        "seconds": {k: round(v, 3) for k, v in timings.items()},
    }
    return Extraction(model, prep.keep, xyz, codes, seg.labels, prep.normals, prep, space, area, seg, p)


def build_model(cloud: PointCloud, seg: Segments, space: SpaceGrid, params: ExtractParams) -> SemanticModel:
    """The semantic model, in world coordinates, from the segments and space cells."""
    off = np.asarray(cloud.offset, dtype=float)

    def w(v):
        return [round(float(x), 3) for x in (np.asarray(v) + off)]

    objects = []
    for i in range(len(seg)):
        objects.append(SemanticObject(
            id=i, area_class=CODE_TO_CLASS[int(seg.area_class[i])], bbox_min=w(seg.bbox_min[i]),
            bbox_max=w(seg.bbox_max[i]), points=int(seg.count[i]), centroid=w(seg.centroid[i]),
            obb_centre=w(seg.obb_centre[i]), obb_half=[round(float(x), 3) for x in seg.obb_half[i]],
            obb_yaw_deg=round(float(np.degrees(seg.obb_yaw[i])), 2)))
    cells = []
    status = space.status
    for i, j, k in np.ndindex(status.shape):
        lo, hi = space.cell_bounds((i, j, k))
        cells.append(SpaceCell(index=[i, j, k], bbox_min=w(lo), bbox_max=w(hi),
                               status=STATUS_NAMES[int(status[i, j, k])], points=int(space.count[i, j, k]),
                               fill=round(float(space.fill[i, j, k]), 4)))
    origins = [] if cloud.scanner_origins is None else [w(o) for o in cloud.scanner_origins]
    return SemanticModel(source=cloud.source or "", objects=objects, space_cells=cells, params=params.to_dict(),
                         crs_wkt=cloud.crs_wkt, scanner_origins=origins)

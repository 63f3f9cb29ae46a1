"""The pipeline is data: a registry of named stages, and JSON documents that name them with their parameters.

A pipeline document, in the manner of PDAL's::

    {"pipeline": [
      {"stage": "preprocess", "filter_radius": 0.3, "min_neighbours": 5},
      {"stage": "space", "cell": 10.0},
      {"stage": "area", "grid": "3d", "cell": 2.0, "major_fraction": 0.3},
      {"stage": "segment", "distance": 0.2}
    ]}

Each stage of :data:`REGISTRY` appears once, in the registry's order, since
each takes what the ones before it produced; an optional stage (damage,
kinds) may be left out, and runs with its defaults. Its other keys are parameters of
its parameter class (:mod:`extractors.params`); a parameter left out keeps its
default. :func:`~extractors.extract.extract` runs the stages in order, and
every :class:`~extractors.model.SemanticModel` records the stages it ran with
all their parameters (:func:`pipeline_record`), so that loading a model as a
pipeline runs the same extraction again. The profiles are pipelines too
(:func:`profile_pipeline`).
"""

from __future__ import annotations

import difflib
import json
import types
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any, get_type_hints

import numpy as np

from .area import AreaResult, classify_area, dim_points
from .damage import DamageResult, estimate_damage
from .grid import gather_rows
from .params import (
    PROFILES,
    AreaParams,
    DamageParams,
    ExtractParams,
    KindParams,
    PreprocessParams,
    SegmentParams,
    SpaceParams,
    TerrainParams,
)
from .pointcloud import PointCloud
from .preprocess import PreprocessResult, preprocess
from .segment import Segments, segment
from .space import SpaceGrid, classify_space
from .terrain import TerrainGrid, terrain_grid

MODEL_FORMAT_PREFIX = "sss-semantic-model/"


class PipelineError(ValueError):
    """A pipeline document that cannot run: the message names the stage, the parameter and the problem."""


@dataclass
class StageData:
    """What the stages hand on to each other while they run on one cloud."""

    cloud: PointCloud
    prep: PreprocessResult | None = None
    xyz: np.ndarray | None = None        # (n_kept, 3) the points that survived preprocessing
    space: SpaceGrid | None = None
    area: AreaResult | None = None
    segments: Segments | None = None
    damage: DamageResult | None = None
    kinds: np.ndarray | None = None      # (m,) each object's kind (extractors.kinds.KINDS)
    terrain: TerrainGrid | None = None


@dataclass(frozen=True)
class Stage:
    """A named stage: its parameter class and the function that runs it, ``run(data, params)``.

    An optional stage may be left out of a pipeline document (its defaults apply): a stage added after
    documents were saved, so that they still run.
    """

    name: str
    params: type
    run: Callable[[StageData, Any], None]
    optional: bool = False


def run_preprocess(data: StageData, p: PreprocessParams) -> None:
    """Radius filter and normals; refuse a cloud of which no point survives, naming its extent."""
    cloud = data.cloud
    data.prep = preprocess(cloud.xyz, p, origins=cloud.scanner_origins, scanner_index=cloud.scanner_index)
    data.xyz = gather_rows(np.ascontiguousarray(cloud.xyz, dtype=np.float64), np.flatnonzero(data.prep.keep))
    if len(data.xyz) == 0:
        span = cloud.xyz.max(axis=0) - cloud.xyz.min(axis=0)
        raise ValueError(
            f"no point survived preprocessing: {len(cloud):,} points over {span[0]:.1f} x {span[1]:.1f} x "
            f"{span[2]:.1f} m are too sparse for a {p.filter_radius} m radius filter. If the coordinates "
            f"are not metres, give the unit (--units); for an airborne scan use --profile airborne, or set "
            f"--preprocess-filter-radius and --preprocess-normal-radius")


def run_space(data: StageData, p: SpaceParams) -> None:
    """Space cells from every input point (``points="raw"``) or from the kept ones."""
    xyz = data.cloud.xyz if p.points == "raw" else data.xyz
    data.space = classify_space(xyz, data.cloud.scanner_origins, p)


def run_area(data: StageData, p: AreaParams) -> None:
    """Area classes of the kept points from their normals, curvature, planarity and returns."""
    prep = data.prep
    later = data.cloud.later_returns()
    if later is not None:
        later = later[prep.keep]
    intensity = None if data.cloud.intensity is None else np.asarray(data.cloud.intensity)[prep.keep]
    data.area = classify_area(data.xyz, prep.normals, p, curvature=prep.curvature, planarity=prep.planarity,
                              later=later, dim=dim_points(intensity, p.rough_intensity))


def run_segment(data: StageData, p: SegmentParams) -> None:
    """Objects grown from the area classes, with the heap and rough masks the area stage found."""
    area = data.area
    data.segments = segment(data.xyz, area.codes, p, heap=area.heap, rough=area.rough,
                            origins=data.cloud.scanner_origins)


def run_damage(data: StageData, p: DamageParams) -> None:
    """Each building's damage state from its wall share and roofline."""
    seg = data.segments
    data.damage = estimate_damage(data.xyz, data.prep.normals, seg.labels, seg.area_class, p)


def run_kinds(data: StageData, p: KindParams) -> None:
    """Each object's kind (tree, bush, vehicle, pole, cable, debris heap, ...) from its boxes and damage."""
    from .damage import DAMAGE_STATES
    from .kinds import ground_clearance, object_kinds
    from .pointcloud import ASPRS_GROUND

    seg = data.segments
    collapsed = None
    if data.damage is not None:
        collapsed = data.damage.state == DAMAGE_STATES.index("collapsed")
    clearance = ground_clearance(seg.bbox_min, seg.centroid, data.xyz[seg.codes == ASPRS_GROUND])
    data.kinds = object_kinds(seg.area_class, seg.obb_half, seg.bbox_min, seg.bbox_max, collapsed, p, clearance)


def run_terrain(data: StageData, p: TerrainParams) -> None:
    """The ground's height, slope and roughness, and what stands there, on a 2D grid aligned in world
    coordinates."""
    anchor = -np.asarray(data.cloud.offset, dtype=float)[:2]
    data.terrain = terrain_grid(data.xyz, data.segments.codes, cell=p.cell, min_points=p.min_points, anchor=anchor)


# The stages in the order they run: radius filter and normals; space cells (free, dangerous, attention
# needed, unknown); area classes (ground, building, vegetation, other); objects by seed growth; each
# building's damage state; each object's kind; the terrain grid ground robots plan on.
REGISTRY = {stage.name: stage for stage in (
    Stage("preprocess", PreprocessParams, run_preprocess),
    Stage("space", SpaceParams, run_space),
    Stage("area", AreaParams, run_area),
    Stage("segment", SegmentParams, run_segment),
    Stage("damage", DamageParams, run_damage, optional=True),
    Stage("kinds", KindParams, run_kinds, optional=True),
    Stage("terrain", TerrainParams, run_terrain, optional=True),
)}
ORDER = ", ".join(REGISTRY)


def pipeline_record(params: ExtractParams) -> list[dict]:
    """The stages with every parameter, as a model saves them: ``[{"stage": name, **params}, ...]``.

    Values are the parameter objects' own (``area.major_fraction`` stays
    null when the grid's default C applies), so that loading the record and
    changing the grid behaves as the original flags would.

    Parameters
    ----------
    params : ExtractParams
        The parameters of every stage.

    Returns
    -------
    stages : list of dict
        One dict per stage of :data:`REGISTRY`, in order.

    Examples
    --------
    >>> record = pipeline_record(ExtractParams().with_overrides({"segment.distance": 0.25}))
    >>> [s["stage"] for s in record], record[3]["distance"], record[2]["major_fraction"]
    (['preprocess', 'space', 'area', 'segment', 'damage', 'kinds', 'terrain'], 0.25, None)
    """
    return [{"stage": name, **asdict(getattr(params, name))} for name in REGISTRY]


def pipeline_document(params: ExtractParams) -> dict:
    """The pipeline document of ``params``: ``{"pipeline": pipeline_record(params)}``.

    Examples
    --------
    >>> doc = pipeline_document(ExtractParams())
    >>> load_pipeline(json.dumps(doc)) == ExtractParams()
    True
    """
    return {"pipeline": pipeline_record(params)}


def profile_pipeline(name: str) -> dict:
    """A profile as a pipeline document: each stage with the values the profile changes.

    The profiles themselves stay the ``{"group.name": value}`` tables of
    :data:`~extractors.params.PROFILES`, the one place that the command line
    reads without loading the stages.

    Parameters
    ----------
    name : str
        "terrestrial" (the defaults) or "airborne".

    Returns
    -------
    document : dict
        ``{"pipeline": [...]}`` with every stage, each with only the changed parameters.

    Examples
    --------
    >>> profile_pipeline("airborne")["pipeline"][0]
    {'stage': 'preprocess', 'filter_radius': 3.0, 'min_neighbours': 1, 'normal_radius': 3.0}
    >>> load_pipeline(profile_pipeline("airborne")) == ExtractParams.profile("airborne")
    True
    """
    if name not in PROFILES:
        raise PipelineError(f"unknown profile {name!r}; expected one of {', '.join(PROFILES)}")
    stages = {stage: {"stage": stage} for stage in REGISTRY}
    for key, value in PROFILES[name].items():
        stage, _, param = key.partition(".")
        stages[stage][param] = value
    return {"pipeline": list(stages.values())}


def load_pipeline(source, base: ExtractParams | None = None) -> ExtractParams:
    """Read and check a pipeline document; the parameters of every stage.

    Parameters
    ----------
    source : dict, list, str or path-like
        A pipeline document (``{"pipeline": [...]}``), its list of stages, a
        semantic model (a model file or its dict; a ``sss-semantic-model/1``
        model, which saved no pipeline, runs again from its ``params``), JSON
        text, or the path of a JSON file holding one of these.
    base : ExtractParams, optional
        The values of the parameters that the document leaves out (the defaults by default).

    Returns
    -------
    params : ExtractParams
        One parameter object per stage.

    Raises
    ------
    PipelineError
        Malformed JSON, an unknown or repeated stage, a missing stage, stages
        out of order, an unknown parameter or a value of the wrong type or
        range; the message names the file, the stage and the parameter.

    Examples
    --------
    >>> p = load_pipeline({"pipeline": [{"stage": "preprocess"}, {"stage": "space", "cell": 5},
    ...                                 {"stage": "area", "grid": "2d"}, {"stage": "segment"}]})
    >>> p.space.cell, p.area.grid, p.area.major
    (5.0, '2d', 0.2)
    >>> load_pipeline('{"pipeline": [{"stage": "preprocess"}, {"stage": "area"}]}')  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    extractors.pipeline.PipelineError: pipeline: missing stage(s) space, segment; a pipeline runs preprocess, ...
    """
    where, doc = _read(source)
    stages = _stage_list(where, doc)
    names = [_stage_name(where, k, entry) for k, entry in enumerate(stages, 1)]
    _check_order(where, names)
    base = base or ExtractParams()
    groups = {f.name: getattr(base, f.name) for f in fields(ExtractParams)}
    for name, entry in zip(names, stages, strict=True):
        given = {key: value for key, value in entry.items() if key != "stage"}
        groups[name] = _stage_params(where, REGISTRY[name], groups[name], given)
    return ExtractParams(**groups)


def _read(source) -> tuple[str, Any]:
    """Where the document comes from (for messages) and its parsed JSON."""
    if isinstance(source, (dict, list)):
        return "pipeline", source
    if isinstance(source, str) and source.lstrip()[:1] in ("{", "["):
        where, text = "pipeline", source
    else:
        path = Path(source)
        if not path.is_file():
            raise PipelineError(f"{path}: no such pipeline file")
        where, text = str(path), path.read_text(encoding="utf-8")
    try:
        return where, json.loads(text)
    except json.JSONDecodeError as e:
        raise PipelineError(f"{where}: not valid JSON: line {e.lineno}, column {e.colno}: {e.msg}") from None


def _stage_list(where: str, doc) -> list:
    """The list of stage entries of a document, a bare list, or a semantic model."""
    if isinstance(doc, dict) and str(doc.get("format", "")).startswith(MODEL_FORMAT_PREFIX):
        if doc.get("pipeline") is not None:
            doc = doc["pipeline"]
        elif isinstance(doc.get("params"), dict):
            # a model that saved no pipeline saved every stage's parameters
            doc = [{"stage": name, **doc["params"].get(name, {})} for name in REGISTRY]
        else:
            raise PipelineError(f"{where}: the semantic model records neither a pipeline nor its params")
    elif isinstance(doc, dict):
        extra = sorted(set(doc) - {"pipeline"})
        if extra:
            raise PipelineError(f"{where}: unknown key(s) {', '.join(map(repr, extra))}; a pipeline document "
                                'is {"pipeline": [{"stage": ...}, ...]}')
        if "pipeline" not in doc:
            raise PipelineError(f'{where}: no "pipeline" list; a pipeline document is '
                                '{"pipeline": [{"stage": ...}, ...]}')
        doc = doc["pipeline"]
    if not isinstance(doc, list):
        raise PipelineError(f'{where}: "pipeline" must be a list of stages, got {type(doc).__name__}')
    return doc


def _stage_name(where: str, k: int, entry) -> str:
    """The known stage name of the ``k``-th entry."""
    if not isinstance(entry, dict) or not isinstance(entry.get("stage"), str):
        raise PipelineError(f'{where}: entry {k} must be an object with a "stage" name, got {json.dumps(entry)}')
    name = entry["stage"]
    if name not in REGISTRY:
        raise PipelineError(f"{where}: entry {k}: unknown stage {name!r}{_did_you_mean(name, REGISTRY)}; "
                            f"the stages are {ORDER}")
    return name


def _check_order(where: str, names: list[str]) -> None:
    """Every stage once, in the registry's order."""
    for name in REGISTRY:
        if names.count(name) > 1:
            raise PipelineError(f"{where}: stage {name!r} appears {names.count(name)} times; a pipeline runs "
                                f"{ORDER}, each once")
    missing = [name for name in REGISTRY if name not in names and not REGISTRY[name].optional]
    if missing:
        raise PipelineError(f"{where}: missing stage(s) {', '.join(missing)}; a pipeline runs {ORDER}, each once")
    if names != [name for name in REGISTRY if name in names]:
        raise PipelineError(f"{where}: stages out of order: {', '.join(names)}; each stage takes what the ones "
                            f"before it made, so they run as {ORDER}")


def _stage_params(where: str, stage: Stage, base, given: dict):
    """``base`` (a parameter object of ``stage``) with the ``given`` values, each checked."""
    hints = get_type_hints(stage.params)
    known = [f.name for f in fields(stage.params)]
    values = {}
    for key, value in given.items():
        if key not in hints:
            raise PipelineError(f"{where}: stage {stage.name!r}: unknown parameter {key!r}"
                                f"{_did_you_mean(key, known)}; its parameters are {', '.join(known)}")
        values[key] = _coerce(f"{where}: stage {stage.name!r}: {key}", value, hints[key])
    try:
        return replace(base, **values)
    except ValueError as exc:   # the parameter class's own range checks
        raise PipelineError(f"{where}: stage {stage.name!r}: {exc}") from None


_KINDS = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}


def _coerce(what: str, value, hint):
    """``value`` as the type ``hint`` asks for (an integer is a number too), or a PipelineError."""
    optional = isinstance(hint, types.UnionType) and type(None) in hint.__args__
    if optional:
        hint = next(a for a in hint.__args__ if a is not type(None))
        if value is None:
            return None
    if hint is float and isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if hint is int and isinstance(value, int) and not isinstance(value, bool):
        return value
    if hint in (bool, str) and isinstance(value, hint):
        return value
    kind = _KINDS.get(hint, getattr(hint, "__name__", str(hint))) + (" or null" if optional else "")
    raise PipelineError(f"{what} must be {kind}, got {json.dumps(value)}")


def _did_you_mean(word: str, choices) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""

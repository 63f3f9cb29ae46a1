"""The semantic model the extractors hand to the knowledge base: objects, space cells, parameters, source.

Plain dataclasses with a JSON round trip, so that ``sss extract`` can write a
model that a later ``sss kb`` step (or any other tool) reads back exactly.
Coordinates are world coordinates in metres (the cloud's offset added back).

The JSON's ``format`` is ``sss-semantic-model/5``: version 1 plus
``pipeline``, the stages that ran with all their parameters
(:func:`~extractors.pipeline.pipeline_record`), (version 3) each
building's ``damage``: its state and the measures that gave it
(:mod:`extractors.damage`), (version 4) each object's ``kind``
(:mod:`extractors.kinds`) and (version 5) the ``terrain`` grid, a CoverageJSON
coverage (:meth:`extractors.terrain.TerrainGrid.coverage`). Earlier files still
read, with ``pipeline``, ``damage``, ``kind`` and ``terrain`` None.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

AREA_CLASSES = ("ground", "building", "vegetation", "other")
SPACE_STATUSES = ("free", "dangerous", "attention_needed", "unknown")
# the finer kinds an object of each area class may be (extractors.kinds): a debris heap is a collapsed building
KINDS_OF_AREA = {"ground": ("ground",), "building": ("building", "debris heap"), "vegetation": ("tree", "bush"),
                 "other": ("other", "vehicle", "pole", "cable")}
DAMAGE_STATES = ("intact", "damaged", "collapsed")   # what one scan's geometry tells (extractors.damage)
FORMAT = "sss-semantic-model/5"
READABLE_FORMATS = ("sss-semantic-model/1", "sss-semantic-model/2", "sss-semantic-model/3",
                    "sss-semantic-model/4", FORMAT)


@dataclass
class SemanticObject:
    """One segment: a connected set of points of one area class."""

    id: int
    area_class: str                  # one of AREA_CLASSES
    bbox_min: list[float]            # axis-aligned box, world metres
    bbox_max: list[float]
    points: int
    centroid: list[float]
    obb_centre: list[float] | None = None   # oriented box: horizontal PCA axes, vertical z
    obb_half: list[float] | None = None     # half extents along (major, minor, z)
    obb_yaw_deg: float | None = None        # major axis, degrees from +x toward +y
    # a building's estimate: {"state": one of DAMAGE_STATES, "wall_share": ..., "roofline": ...}
    damage: dict | None = None
    kind: str | None = None                 # one of extractors.kinds.KINDS: tree, bush, vehicle, ...

    def __post_init__(self):
        if self.area_class not in AREA_CLASSES:
            raise ValueError(f"unknown area class {self.area_class!r}; expected one of {AREA_CLASSES}")
        if self.damage is not None and self.damage.get("state") not in DAMAGE_STATES:
            raise ValueError(f"object {self.id}: unknown damage state {self.damage.get('state')!r}; expected one "
                             f"of {DAMAGE_STATES}")
        if self.kind is not None and self.kind not in KINDS_OF_AREA[self.area_class]:
            raise ValueError(f"object {self.id}: a {self.area_class} object cannot be of kind {self.kind!r}; "
                             f"expected one of {KINDS_OF_AREA[self.area_class]}")


@dataclass
class SpaceCell:
    """One cube of the space classification."""

    index: list[int]                 # (i, j, k) in the space grid
    bbox_min: list[float]
    bbox_max: list[float]
    status: str                      # one of SPACE_STATUSES
    points: int
    fill: float                      # fraction of the cell's sub-voxels holding points

    def __post_init__(self):
        if self.status not in SPACE_STATUSES:
            raise ValueError(f"unknown space status {self.status!r}; expected one of {SPACE_STATUSES}")


@dataclass
class SemanticModel:
    """What the extraction pipeline found in one point cloud.

    Attributes
    ----------
    source : str
        Where the cloud came from (a path).
    objects : list of SemanticObject
        The segments.
    space_cells : list of SpaceCell
        Every cell of the space grid.
    params : dict
        The parameters used, one dict per stage, with resolved values (C on its grid).
    stats : dict
        Points in and kept, points per class, each stage's statistics and seconds.
    crs_wkt : str or None
        The coordinate reference system of the world coordinates.
    scanner_origins : list of [x, y, z]
        Scanner positions, world coordinates.
    pipeline : list of dict or None
        The stages that ran, ``[{"stage": name, **parameters}, ...]``, as
        :func:`~extractors.pipeline.load_pipeline` reads it back; None for a
        model read from a version 1 file.
    terrain : dict or None
        The terrain grid in world coordinates as a CoverageJSON coverage
        (:class:`~extractors.terrain.TerrainGrid`); None when the terrain stage
        did not run.

    Examples
    --------
    >>> obj = SemanticObject(id=0, area_class="building", bbox_min=[0, 0, 0], bbox_max=[10, 8, 6], points=5000,
    ...                      centroid=[5, 4, 3])
    >>> model = SemanticModel(source="scan.las", objects=[obj], pipeline=[{"stage": "segment", "distance": 0.2}])
    >>> text = model.to_json()
    >>> SemanticModel.from_json(text) == model, json.loads(text)["format"]
    (True, 'sss-semantic-model/5')
    >>> model.counts()["objects"]
    {'ground': 0, 'building': 1, 'vegetation': 0, 'other': 0}
    """

    source: str
    objects: list[SemanticObject] = field(default_factory=list)
    space_cells: list[SpaceCell] = field(default_factory=list)
    params: dict = field(default_factory=dict)
    stats: dict = field(default_factory=dict)
    crs_wkt: str | None = None
    scanner_origins: list[list[float]] = field(default_factory=list)
    pipeline: list[dict] | None = None
    terrain: dict | None = None

    def to_dict(self) -> dict:
        """The model as JSON-ready dicts and lists, with its ``format``."""
        return {"format": FORMAT, **asdict(self)}

    @classmethod
    def from_dict(cls, d: dict) -> SemanticModel:
        """The model of a dict from :meth:`to_dict` (or of a version 1 file); ValueError naming what is wrong."""
        if d.get("format") not in READABLE_FORMATS:
            raise ValueError(f"not a semantic model: format is {d.get('format')!r}, expected {FORMAT!r} "
                             f"(or {' or '.join(map(repr, READABLE_FORMATS[:-1]))})")
        d = {k: v for k, v in d.items() if k != "format"}
        try:
            d["objects"] = [SemanticObject(**o) for o in d.get("objects", [])]
            d["space_cells"] = [SpaceCell(**c) for c in d.get("space_cells", [])]
            return cls(**d)
        except TypeError as e:
            raise ValueError(f"malformed semantic model: {e}") from None

    def to_json(self, path=None, indent: int | None = 1) -> str:
        """The model as JSON text, also written to ``path`` when given."""
        text = json.dumps(self.to_dict(), indent=indent)
        if path is not None:
            Path(path).write_text(text, encoding="utf-8")
        return text

    @classmethod
    def from_json(cls, text_or_path) -> SemanticModel:
        """The model of JSON text (starting with ``{``) or of a JSON file."""
        text = text_or_path
        is_text = isinstance(text_or_path, str) and text_or_path.lstrip().startswith("{")
        if isinstance(text_or_path, Path) or (isinstance(text_or_path, str) and not is_text):
            text = Path(text_or_path).read_text(encoding="utf-8")
        try:
            d = json.loads(text)
        except json.JSONDecodeError as e:
            raise ValueError(f"semantic model is not valid JSON: line {e.lineno}: {e.msg}") from None
        return cls.from_dict(d)

    def counts(self) -> dict:
        """Objects per area class and cells per space status."""
        return {
            "objects": {c: sum(o.area_class == c for o in self.objects) for c in AREA_CLASSES},
            "space_cells": {s: sum(c.status == s for c in self.space_cells) for s in SPACE_STATUSES},
        }

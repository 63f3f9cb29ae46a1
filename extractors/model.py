"""The semantic model the extractors hand to the knowledge base: objects, space cells, parameters, source.

Plain dataclasses with a JSON round trip, so that ``sss extract`` can write a
model that a later ``sss kb`` step (or any other tool) reads back exactly.
Coordinates are world coordinates in metres (the cloud's offset added back).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

AREA_CLASSES = ("ground", "building", "vegetation", "other")
SPACE_STATUSES = ("free", "dangerous", "attention_needed", "unknown")
FORMAT = "sss-semantic-model/1"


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

    def __post_init__(self):
        if self.area_class not in AREA_CLASSES:
            raise ValueError(f"unknown area class {self.area_class!r}; expected one of {AREA_CLASSES}")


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
    """What the extraction pipeline found in one point cloud."""

    source: str
    objects: list[SemanticObject] = field(default_factory=list)
    space_cells: list[SpaceCell] = field(default_factory=list)
    params: dict = field(default_factory=dict)
    stats: dict = field(default_factory=dict)
    crs_wkt: str | None = None
    scanner_origins: list[list[float]] = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"format": FORMAT, **asdict(self)}

    @classmethod
    def from_dict(cls, d: dict) -> SemanticModel:
        if d.get("format") != FORMAT:
            raise ValueError(f"not a semantic model: format is {d.get('format')!r}, expected {FORMAT!r}")
        d = {k: v for k, v in d.items() if k != "format"}
        try:
            d["objects"] = [SemanticObject(**o) for o in d.get("objects", [])]
            d["space_cells"] = [SpaceCell(**c) for c in d.get("space_cells", [])]
            return cls(**d)
        except TypeError as e:
            raise ValueError(f"malformed semantic model: {e}") from None

    def to_json(self, path=None, indent: int | None = 1) -> str:
        text = json.dumps(self.to_dict(), indent=indent)
        if path is not None:
            Path(path).write_text(text, encoding="utf-8")
        return text

    @classmethod
    def from_json(cls, text_or_path) -> SemanticModel:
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

"""The JSON answers of the API, as Pydantic models (their fields in the order the answers list them)."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator


class Health(BaseModel):
    """The server is up: its version, where the knowledge base is kept, the stored ontology's version IRI,
    its memory allocator and, when asked, the store's size in quads."""

    status: str
    version: str
    store: str = Field(description="'memory', the knowledge base's directory, or the URL of its remote store")
    ontology: str | None
    quads: int | None = Field(None, description="the number of quads, with ?quads=true")
    allocator: str = Field(description="'jemalloc' or 'system': the memory allocator the server's queries run on "
                                       "(sss_kb/allocator.py)")


class Ingest(BaseModel):
    """One ingest graph: its IRI ``g``, its source, the time it was made, the robot and its size ``n``."""

    g: str
    source: str | None
    time: str | None
    robot: str | None
    n: str | None


class Graphs(BaseModel):
    """The named graphs, and the ingests among them."""

    graphs: list[str]
    ingests: list[Ingest]


class Ingested(BaseModel):
    """Where an uploaded document went, and how many triples it added."""

    graph: str
    triples: int


class Finding(BaseModel):
    """One problem a check found, with the IRIs involved."""

    check: str
    message: str
    subjects: list[str]


class OntologyCheck(BaseModel):
    """The `sss ontology check` report; ``individuals`` are those the inconsistency findings name."""

    ok: bool
    consistent: bool | None
    in_owl2_dl: bool | None
    findings: list[Finding]
    individuals: list[str]


class Source(BaseModel):
    """A triple stating a fact: its predicate and its graph."""

    predicate: str
    graph: str


class Fact(BaseModel):
    """An RCC8 fact: the base relations the subject may have to the object; ``implied`` DC is stated nowhere."""

    subject: str
    object: str
    relation: list[str]
    implied: bool
    sources: list[Source]


class Conflict(BaseModel):
    """A minimal set of facts that cannot hold together, and for a triangle why."""

    individuals: list[str]
    reason: str
    facts: list[Fact]


class RCC8Check(BaseModel):
    """The RCC8 network's verdict; ``truncated`` when more conflicts may exist than were reported."""

    consistent: bool
    individuals: int
    facts: int
    by_hand: int
    implied_dc: bool
    truncated: bool
    conflicts: list[Conflict]


class HermitCheck(BaseModel):
    """HermiT's verdict on the ontology and the data (None when it did not run)."""

    consistent: bool | None
    findings: list[Finding]


class Consistency(BaseModel):
    """The `sss consistency` report."""

    ok: bool
    rcc8: RCC8Check
    hermit: HermitCheck


class RuleInfo(BaseModel):
    """One SHACL-AF inference rule: its IRI, label, order (lower runs first) and target classes."""

    iri: str
    label: str
    order: float
    targets: list[str]


class RuleFacts(BaseModel):
    """The facts one rule inferred in a run."""

    rule: str
    label: str
    facts: int


class RulesRun(BaseModel):
    """A run of the rules: facts per rule, provenance triples, rounds to the fixpoint and seconds."""

    rules: list[RuleFacts]
    facts: int
    provenance: int
    rounds: int
    seconds: float


class ShapeViolation(BaseModel):
    """A SHACL violation: the focus node, the property path (null for the node itself) and the message."""

    focus: str
    path: str | None
    message: str


class Validation(BaseModel):
    """The data against the SHACL shapes: whether it conforms, and each violation."""

    conforms: bool
    violations: list[ShapeViolation]


class SiteObject(BaseModel):
    """An object of the site: its kind (area class), box, centroid and footprint (WKT, CRS IRI first), and what
    is known of its damage, victims and check; None where nothing is known."""

    iri: str
    id: str | None
    kind: str
    subclass: str | None = Field(None, description="the class of its finer kind (Tree, Bush, Vehicle, Pole, Cable, "
                                                   "DebrisHeap), when the extraction named one")
    label: str | None
    bbox_min: list[float]
    bbox_max: list[float]
    centroid: list[float] | None
    footprint: str | None
    points: int | None
    damage: str | None
    estimated_damage: str | None
    victim_probability: str | None
    checked: bool | None


class SiteObjects(BaseModel):
    count: int
    objects: list[SiteObject]


class ObjectFact(BaseModel):
    predicate: str
    object: str
    graph: str | None


class ObjectRelation(BaseModel):
    relation: str
    object: str
    graph: str | None = None


class Observation(BaseModel):
    observation: str
    scan: str
    time: str | None
    scanner: str | None
    robot: str | None


class InferredFact(BaseModel):
    predicate: str
    object: str
    rule: str
    why: str | None


class ObjectDetail(BaseModel):
    """One object: every fact about it with its graph, its RCC8 relations, the scans that observed it and the
    rules that inferred facts about it."""

    iri: str
    id: str | None
    facts: list[ObjectFact]
    relations: list[ObjectRelation]
    observations: list[Observation]
    inferred: list[InferredFact]


class SpaceCellAt(BaseModel):
    cell: str
    status: str
    scan: str | None
    time: str | None
    bbox_min: list[float]
    bbox_max: list[float]


class RobotBox(BaseModel):
    bbox_min: list[float]
    bbox_max: list[float]


class NearestCell(BaseModel):
    cell: str
    distance_m: float = Field(description="from the robot box (or the point) to the cell's box; 0 when they touch")
    scan: str | None


class Nearest(BaseModel):
    dangerous: NearestCell | None
    attention_needed: NearestCell | None


class RobotPlaced(BaseModel):
    robot: str
    size: list[float] = Field(description="length, width, height in metres")
    at: list[float]
    pose_from: str | None = Field(description="the scan whose scanner pose placed the robot; null when given")


class SpaceAt(BaseModel):
    """The space cells that hold a point (latest scan first), the nearest dangerous and attention-needed
    cells, and the relations of a robot box placed there."""

    point: list[float]
    cells: list[SpaceCellAt]
    nearest: Nearest
    robot_box: RobotBox | None = None
    relations: list[ObjectRelation] | None = None
    robot: RobotPlaced | None = None


class JobRecord(BaseModel):
    """A background ingest: its status (queued, running, done, failed), the pipeline stage it is at, and then
    its report (``result``) or what went wrong (``error``)."""

    id: str
    source: str
    status: str
    stage: str | None
    stages_done: int
    stages_total: int
    created: str
    started: str | None
    finished: str | None
    result: dict | None
    error: str | None


class PlanRequest(BaseModel):
    """A path to plan: its two ends in site metres, and the robot by its IRI or by its limits."""

    model_config = ConfigDict(populate_by_name=True, extra="forbid")

    start: list[float] = Field(alias="from", min_length=2, max_length=2, description="start x, y, site metres",
                               examples=[[500054.5, 5400037.5]])
    goal: list[float] = Field(alias="to", min_length=2, max_length=2, description="goal x, y, site metres",
                              examples=[[500059.5, 5400068.5]])
    robot: str | None = Field(None, description="IRI of a robot in the knowledge base: its sss:maxSlope and "
                                                "footprint")
    max_slope: float | None = Field(None, gt=0, le=90, description="maximum slope, degrees (over the robot's; "
                                                                   "with neither, traversability is by label)")
    footprint: list[float] | None = Field(None, min_length=2, max_length=2,
                                          description="length, width in metres (over the robot's)")
    max_step: float | None = Field(None, ge=0, description="highest step between neighbouring cells, m")
    max_roughness: float | None = Field(None, ge=0, description="roughest ground, RMS from the plane, m")
    method: Literal["diffusion", "shortest"] = Field("diffusion", description="the paper's harmonic potential "
                                                                              "field, or Dijkstra")
    scan: str | None = Field(None, description="plan on this scan's terrain alone")
    unknown_passable: bool = Field(False, description="let the robot into cells no point fell in")
    lonlat: bool = Field(False, description="the ends are WGS 84 longitude, latitude, and so is the path (for a "
                                            "site whose scans have a CRS)")

    @field_validator("start", "goal", "footprint")
    @classmethod
    def _finite(cls, v, info):
        if v is not None and not all(math.isfinite(x) for x in v):
            raise ValueError("must be finite numbers")
        if v is not None and info.field_name == "footprint" and min(v) < 0:
            raise ValueError("a footprint's length and width must not be negative")
        return v


def _finite_points(v):
    if v is not None and not all(math.isfinite(x) for p in v for x in (p if isinstance(p, list) else [p])):
        raise ValueError("must be finite numbers")
    return v


class SimulateRequest(BaseModel):
    """A run of the simulator: a robot (or a virtual box) along a path planned between two points, or along
    waypoints."""

    model_config = ConfigDict(populate_by_name=True, extra="forbid")

    robot: str | None = Field(None, description="a robot of the knowledge base: its box and its limits")
    start: list[float] | None = Field(None, alias="from", min_length=2, max_length=2,
                                      description="plan the path from here, site metres")
    goal: list[float] | None = Field(None, alias="to", min_length=2, max_length=2, description="to here")
    waypoints: list[list[float]] | None = Field(None, min_length=1, max_length=10_000,
                                                description="the path itself: [x, y, z] of the box's bottom centre")
    size: list[float] | None = Field(None, min_length=3, max_length=3, description="length, width, height, m")
    speed: float = Field(1.0, gt=0, le=100, description="m/s along the path")
    step: float = Field(0.25, ge=0.01, le=100, description="m the box moves in one time step")
    method: Literal["diffusion", "shortest"] = "diffusion"
    max_slope: float | None = Field(None, gt=0, le=90)
    virtual: bool = Field(False, description="the box is a virtual shape, not the robot")
    time: str | None = Field(None, description="the run's start, xsd:dateTime (default now)")

    @field_validator("start", "goal", "size")
    @classmethod
    def _finite(cls, v, info):
        _finite_points(v)
        if v is not None and info.field_name == "size" and min(v) <= 0:
            raise ValueError("a box's length, width and height must be positive")
        return v

    @field_validator("waypoints")
    @classmethod
    def _points(cls, v):
        if v is not None and any(len(p) != 3 for p in v):
            raise ValueError("each waypoint is [x, y, z]")
        return _finite_points(v)


class HypothesisRequest(BaseModel):
    """If ``building`` collapses into a heap ``heap_height`` high, is the path from ``from`` to ``to`` open?"""

    model_config = ConfigDict(populate_by_name=True, extra="forbid")

    building: str = Field(description="IRI of a building of the site")
    start: list[float] = Field(alias="from", min_length=2, max_length=2)
    goal: list[float] = Field(alias="to", min_length=2, max_length=2)
    robot: str | None = None
    max_slope: float | None = Field(None, gt=0, le=90)
    heap_height: float = Field(5.0, gt=0, le=50, description="m")
    block: float = Field(1.5, ge=0.2, le=10, description="edge of a rubble block, m")
    method: Literal["diffusion", "shortest"] = "diffusion"
    step: float = Field(0.25, ge=0.01, le=100)
    seed: int = 0

    @field_validator("start", "goal")
    @classmethod
    def _finite(cls, v):
        return _finite_points(v)


class BuildingState(BaseModel):
    """What the command post states about a building; a member left out is left as it was."""

    model_config = ConfigDict(extra="forbid")

    checked: bool | None = Field(None, description="a team has searched it")
    use: str | None = Field(None, description="its use, a class of GET /building-uses",
                            examples=["ResidentialBuilding"])
    live_victims: int | None = Field(None, ge=0, le=10_000, description="live victims found in it")

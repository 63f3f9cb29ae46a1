"""The parameters of every extraction stage, one frozen dataclass per stage, and the profiles.

Each default is the paper's value where the paper gives one (A = 0.3 m,
B = 2 m, C = 20 % on the 2D grid and 30 % on the 3D grid, D = 10, E = 15
degrees, F = 0.2 m, 10 m space cells, 2000 points, 100 points per checked
cell). This module imports no numba, so the command line can list the
parameters without compiling anything.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields, replace


@dataclass(frozen=True)
class PreprocessParams:
    """Parameters of :func:`preprocess`; the defaults are the values SSS uses.

    Attributes
    ----------
    filter_radius : float
        Radius filter: the radius (m) within which neighbours are counted.
    min_neighbours : int
        Radius filter: a point with fewer than this many other points within
        ``filter_radius`` is dropped (Open3D's ``remove_radius_outlier(nb_points)``
        keeps exactly the same points).
    normal_radius : float
        PCA normals: the largest distance (m) of a neighbour.
    normal_neighbours : int
        PCA normals: at most this many nearest neighbours (the point itself included).
    min_normal_neighbours : int
        A point with fewer neighbours than this gets no normal and is dropped.
    degenerate_ratio : float
        A neighbourhood whose middle eigenvalue is below this fraction of the
        largest (the points lie on a line) gets no normal and is dropped.
    """

    filter_radius: float = 0.3
    min_neighbours: int = 5
    normal_radius: float = 0.3
    normal_neighbours: int = 30
    min_normal_neighbours: int = 3
    degenerate_ratio: float = 1e-6

    def __post_init__(self):
        for name in ("filter_radius", "normal_radius"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.min_neighbours < 1 or self.normal_neighbours < 3 or self.min_normal_neighbours < 3:
            raise ValueError("min_neighbours must be >= 1, normal_neighbours and min_normal_neighbours >= 3")
        if self.min_normal_neighbours > self.normal_neighbours:
            raise ValueError("min_normal_neighbours cannot exceed normal_neighbours")

    def to_dict(self) -> dict:
        """The parameters by name, as the model and the processing records save them."""
        return asdict(self)


@dataclass(frozen=True)
class SpaceParams:
    """Parameters of :func:`classify_space`; defaults are the paper's.

    Attributes
    ----------
    cell : float
        Edge of the cubic space cells, m.
    dangerous_points : int
        A cell with more points than this is dangerous (unless attention needed).
    attention_max_points : int
        Attention needed: fewer points than this.
    attention_max_fill : float
        Attention needed: at most this fraction of the cell's sub-voxels hold points.
    fill_divisions : int
        Sub-voxels per cell edge for the fill measure.
    max_range : float
        The scanner's maximum range, m (Z+F Imager 5010: 187 m); empty cells
        beyond half of it from every scanner are unknown.
    points : str
        Which points the pipeline classifies the space from: "raw", every
        input point (a thin cable returns a handful of points, which the
        radius filter removes, and a few stray points are worth attention),
        or "filtered", the points that survive preprocessing.
    """

    cell: float = 10.0
    dangerous_points: int = 0
    attention_max_points: int = 2000
    attention_max_fill: float = 0.05
    fill_divisions: int = 10
    max_range: float = 187.0
    points: str = "raw"

    def __post_init__(self):
        if not self.cell > 0 or not self.max_range > 0:
            raise ValueError("space cell edge and scanner range must be positive")
        if not 1 <= self.fill_divisions <= 64:
            raise ValueError(f"fill_divisions must be in 1..64, got {self.fill_divisions}")
        if self.points not in ("raw", "filtered"):
            raise ValueError(f"space points must be 'raw' or 'filtered', got {self.points!r}")
        if not 0 <= self.attention_max_fill <= 1:
            raise ValueError(f"attention_max_fill is a fraction, got {self.attention_max_fill}")

    def to_dict(self) -> dict:
        """The parameters by name, as the model and the processing records save them."""
        return asdict(self)


@dataclass(frozen=True)
class AreaParams:
    """Parameters of :func:`classify_area`; A..E are the paper's.

    Attributes
    ----------
    grid : str
        "3d" (B x B x H cells, the paper's choice for its results) or "2d" (B x B columns).
    ground_distance : float
        A: largest distance (m) of a ground seed point from the RANSAC plane.
    cell : float
        B: grid cell edge, m.
    cell_height : float
        H: 3D grid cell height, m.
    major_fraction : float or None
        C: lower bound of a "major" group; None means 0.2 on the 2D grid and 0.3 on the 3D grid.
    vegetation_groups : int
        D: more direction groups than this means vegetation.
    extension_deg : float
        E: normal difference (degrees) for ground seed, growth and extension.
    ground_extension : bool
        Run the paper's ground extension step (phase 4).
    extension_height : float or None
        A point the extension makes ground lies at most this high (m) above the highest ground
        point in its column and the 8 around it; None: no limit, as in the paper. The flat top
        of a crushed car or a slab faces up like the ground next to it.
    min_cell_points : int
        Only cells with at least this many points are checked.
    bin_deg : float
        Width of a direction group (histogram bin), degrees.
    min_group_points : int
        A bin counts as a group when it holds at least this many points.
    ransac_iterations : int
        RANSAC planes tried (ground seed, and per cell on the 2D grid).
    ground_method : str
        "growth": the seed plane, then ground growth (terrestrial scans, the
        default); "plane": the paper's seed plane alone; "surface": the lowest
        smooth surface (airborne scans, steep built-up slopes).
    ground_voxel : float
        Growth: voxel edge, m.
    ground_link : float
        Growth: largest distance between linked voxel centroids, m.
    ground_step : float
        Growth: largest offset of a voxel centroid from its neighbour's tangent plane, m.
    ground_max_slope_deg : float
        Growth: points whose normal is steeper than this are never ground.
    surface_cell, surface_slope, surface_window, surface_threshold, surface_slope_scale : float
        Lowest surface: grid cell (m), slope limit of the opening (m per m),
        largest object (m), height above the surface still ground (m), and
        the extra height allowed per unit of local slope (m per m).
    surface_phases : int
        Lowest surface: the mean of the surfaces on ``surface_phases`` squared
        grids, shifted by fractions of a cell (1: one grid).
    rough_planarity : float
        With planarities given: a point is rough below this planarity
        ((lambda_mid - lambda_min) / lambda_max; medians on the synthetic
        scan, from ``bench/extract.py``: standing buildings 0.80, collapsed
        0.79, trees 0.32, bushes 0.30).
    rough_curvature : float
        With only curvatures given: a point is rough above this surface
        variation (lambda_min / sum; a plane with 2 mm noise is about 1e-3,
        leaves 0.03 to 0.2).
    vegetation_rough_fraction : float
        With planarities or curvatures given: a cell with more than D groups is
        vegetation only when at least this fraction of its points is rough;
        otherwise it is a heap of planar slabs, i.e. rubble, and building.
    rough_measure : str
        What makes a point rough when both are given: "planarity" (below
        ``rough_planarity``; tells leaves from rubble in a terrestrial scan) or
        "curvature" (above ``rough_curvature``; a canopy seen from above is
        planar enough at its normals' scale, but curved).
    rough_returns : bool
        A point whose pulse returned again after it (light that went on
        through foliage) is rough too, where the file records the returns.
    rough_intensity : float or None
        A point among the dimmest ``rough_intensity`` fraction of the scan's
        intensities is rough too (a crown splits a pulse's energy among its
        returns), where the file records intensities. None: off, the default,
        since on the labelled airborne scans it lowers the overall accuracy
        (``bench/real_scans.py``, the intensity cue).
    canopy_rough_fraction : float or None
        A cell with a dominating or major group is vegetation instead of
        building when at least this fraction of its points is rough: a crown
        seen from above shows one direction. None: off (a terrestrial scan
        sees crowns from the side, as many directions).
    seed : int
        Random seed of the RANSAC searches.
    """

    grid: str = "3d"
    ground_distance: float = 0.3
    cell: float = 2.0
    cell_height: float = 2.0
    major_fraction: float | None = None
    vegetation_groups: int = 10
    extension_deg: float = 15.0
    ground_extension: bool = True
    extension_height: float | None = 0.3
    min_cell_points: int = 100
    bin_deg: float = 15.0
    min_group_points: int = 2
    ransac_iterations: int = 200
    ground_method: str = "growth"
    ground_voxel: float = 0.25
    ground_link: float = 0.6
    ground_step: float = 0.15
    ground_max_slope_deg: float = 50.0
    surface_cell: float = 1.0
    surface_slope: float = 0.15
    surface_window: float = 24.0
    surface_threshold: float = 0.3
    surface_slope_scale: float = 1.5
    surface_phases: int = 3
    rough_curvature: float = 0.02
    rough_planarity: float = 0.3
    vegetation_rough_fraction: float = 0.35
    rough_measure: str = "planarity"
    rough_returns: bool = True
    rough_intensity: float | None = None
    canopy_rough_fraction: float | None = None
    seed: int = 0

    def __post_init__(self):
        if self.ground_method not in ("growth", "plane", "surface"):
            raise ValueError(f"ground_method must be 'growth', 'plane' or 'surface', got {self.ground_method!r}")
        if self.grid not in ("2d", "3d"):
            raise ValueError(f"grid must be '2d' or '3d', got {self.grid!r}")
        for name in ("ground_distance", "cell", "cell_height", "bin_deg", "ground_voxel", "ground_link"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.major_fraction is not None and not 0 < self.major_fraction <= 0.5:
            raise ValueError(f"major_fraction C must be in (0, 0.5], got {self.major_fraction}")
        if self.rough_measure not in ("planarity", "curvature"):
            raise ValueError(f"rough_measure must be 'planarity' or 'curvature', got {self.rough_measure!r}")
        if self.rough_intensity is not None and not 0 < self.rough_intensity < 1:
            raise ValueError(f"rough_intensity is a fraction in (0, 1), got {self.rough_intensity}")
        if self.canopy_rough_fraction is not None and not 0 < self.canopy_rough_fraction <= 1:
            raise ValueError(f"canopy_rough_fraction is a fraction in (0, 1], got {self.canopy_rough_fraction}")

    @property
    def major(self) -> float:
        """C in use: ``major_fraction``, or the paper's value for the grid (0.2 on 2D, 0.3 on 3D)."""
        if self.major_fraction is not None:
            return self.major_fraction
        return 0.2 if self.grid == "2d" else 0.3

    def to_dict(self) -> dict:
        """The parameters by name, with C resolved on its grid (the value that ran)."""
        return {**asdict(self), "major_fraction": self.major}


@dataclass(frozen=True)
class SegmentParams:
    """Parameters of :func:`segment`.

    Attributes
    ----------
    distance : float
        F: a point within this distance (m) of an object's point, with the same class, joins it.
    min_points : int
        Segments with fewer points are left out of the model (their points keep their class).
    merge_gap, merge_gap_z : float or None, float
        Segments of one class whose boxes come within ``merge_gap`` (m)
        across and ``merge_gap_z`` vertically are merged: far from the scanner
        a surface breaks into pieces farther apart than F (None: no merging,
        the paper's rule alone).
    wall_gap : float
        A piece of wall (a building slab thinner than ``slab_max_thickness``)
        joins the building pieces it meets when lengthened by this much (m)
        at each end: a wall breaks at every door and window. 0: off.
    heap_fraction : float
        With a heap mask given (points in cells of many direction groups):
        touching building and vegetation segments with more than this fraction
        of heap points take the majority class (rubble or a crown); 1: off.
    ground_cell, ground_clearance : float
        Building points less than ``ground_clearance`` (m) above the lowest
        ground point of their ``ground_cell`` (m) column do not count in the
        boxes that merge and join pieces.
    foliage_rough_fraction : float
        With a rough mask given (foliage-like neighbourhoods): a vegetation
        segment with at least this fraction of rough points stays vegetation
        even when the heap it touches is mostly building (a tree beside rubble).
    building_min_height, building_min_footprint, slab_max_thickness : float
        A building segment lower (m) and smaller in footprint (m2) than these,
        and thicker than a wall (m), is a car, a container or a loose block:
        it becomes "other".
    pillar_max_width : float
        A building segment narrower than this (m) is a trunk (touching
        vegetation: vegetation) or a pole (other).
    fragment_reach : float
        A segment of fewer than ``min_points`` points (a far surface breaks into
        fragments wider apart than F) joins the nearest segment of its class whose
        box comes within this distance (m); otherwise its points stay without an
        object. 0: off.
    """

    distance: float = 0.2
    min_points: int = 30
    merge_gap: float | None = 1.0
    merge_gap_z: float = 3.0
    wall_gap: float = 3.0
    heap_fraction: float = 0.5
    ground_cell: float = 2.0
    ground_clearance: float = 0.3
    foliage_rough_fraction: float = 0.35
    building_min_height: float = 2.5
    building_min_footprint: float = 15.0
    slab_max_thickness: float = 0.6
    pillar_max_width: float = 1.5
    fragment_reach: float = 2.0

    def __post_init__(self):
        if not self.distance > 0:
            raise ValueError(f"segment distance F must be positive, got {self.distance}")
        if self.min_points < 1:
            raise ValueError("min_points must be at least 1")

    def to_dict(self) -> dict:
        """The parameters by name, as the model and the processing records save them."""
        return asdict(self)


@dataclass(frozen=True)
class DamageParams:
    """Parameters of :func:`~extractors.damage.estimate_damage`: each building's damage from its own points.

    A standing building is mostly walls, and its roofline (the top of each wall, seen from the street)
    is straight; rubble has no walls, and a broken or sagging roof breaks the roofline. The estimate
    tells the three states a terrestrial scan can: intact (no or light damage), damaged (medium or
    heavy) and collapsed. A scan from above sees roofs and no walls, so the airborne profile turns
    it off.

    Attributes
    ----------
    enabled : bool
        Estimate the damage (False: no building gets an estimate).
    min_points : int
        A building with fewer points is too little seen to judge: no estimate.
    wall_max_nz : float
        A point whose normal has a vertical component below this (|n_z|) lies on a wall.
    collapsed_wall_share : float
        A building with a smaller share of wall points is collapsed: a pile, not walls.
    side_band : float
        The points within this distance (m) of a side of the footprint rectangle are that side's facade.
    column : float
        The width (m) of the facade columns whose highest point traces the roofline.
    min_columns : int
        A side with fewer columns seen is not judged.
    roofline_tolerance : float
        A column whose top lies farther (m) than this from its side's median top breaks the roofline.
    damaged_roofline : float
        A standing building with a larger share of broken columns (mean over its sides) is damaged.
    """

    enabled: bool = True
    min_points: int = 500
    wall_max_nz: float = 0.3
    collapsed_wall_share: float = 0.6
    side_band: float = 1.0
    column: float = 0.5
    min_columns: int = 4
    roofline_tolerance: float = 0.1
    damaged_roofline: float = 0.4

    def __post_init__(self):
        for name in ("side_band", "column", "roofline_tolerance"):
            if not getattr(self, name) > 0:
                raise ValueError(f"damage {name} must be positive, got {getattr(self, name)}")
        for name in ("wall_max_nz", "collapsed_wall_share", "damaged_roofline"):
            if not 0 <= getattr(self, name) <= 1:
                raise ValueError(f"damage {name} must lie in [0, 1], got {getattr(self, name)}")
        if self.min_points < 1 or self.min_columns < 1:
            raise ValueError("damage min_points and min_columns must be at least 1")

    def to_dict(self) -> dict:
        """The parameters by name, as the model and the processing records save them."""
        return asdict(self)


@dataclass(frozen=True)
class KindParams:
    """Parameters of :func:`~extractors.kinds.object_kinds`: the sizes that name an object more finely.

    They are the sizes of the things themselves (a car to a van, a street-light pole, a power line),
    not of one scene.

    Attributes
    ----------
    tree_min_height : float
        A vegetation object at least this tall (m) is a tree, a lower one a bush.
    vehicle_min_length, vehicle_max_length, vehicle_min_width, vehicle_max_width, vehicle_min_height, \
vehicle_max_height : float
        An "other" object whose oriented box lies within these (m) is a vehicle (from a crushed car,
        0.5 m high, to a van; no least width, since a car seen from one side is its side alone).
    pole_max_width, pole_min_height : float
        An "other" object no wider (m) than this and at least this tall is a pole.
    cable_max_width, cable_min_length, cable_max_height : float
        An "other" object this thin, this long and this flat (m) is a cable.
    cable_min_clearance : float
        A cable hangs at least this high (m) above the ground.
    standing_clearance : float
        A pole or a vehicle stands on the ground: its lowest point within this (m) of it.
    """

    tree_min_height: float = 3.0
    vehicle_min_length: float = 2.5
    vehicle_max_length: float = 7.0
    vehicle_min_width: float = 0.0
    vehicle_max_width: float = 2.8
    vehicle_min_height: float = 0.5
    vehicle_max_height: float = 3.0
    pole_max_width: float = 1.0
    pole_min_height: float = 2.5
    cable_max_width: float = 0.5
    cable_min_length: float = 3.0
    cable_max_height: float = 1.0
    cable_min_clearance: float = 2.0
    standing_clearance: float = 1.0

    def __post_init__(self):
        for name in ("length", "width", "height"):
            lo, hi = getattr(self, f"vehicle_min_{name}"), getattr(self, f"vehicle_max_{name}")
            if not 0 <= lo <= hi:
                raise ValueError(f"vehicle {name} must run from a low to a higher bound, got {lo} to {hi}")

    def to_dict(self) -> dict:
        """The parameters by name, as the model and the processing records save them."""
        return asdict(self)


@dataclass(frozen=True)
class TerrainParams:
    """Parameters of :func:`~extractors.terrain.terrain_grid`: the 2D grid ground robots plan on.

    Attributes
    ----------
    cell : float
        Edge of a terrain cell (m). The grid's lines fall on multiples of it in world coordinates, so
        that the grids of several scans of one site line up.
    min_points : int
        Fewest ground points a cell needs for a height, and its 3 x 3 window for a slope.
    """

    cell: float = 1.0
    min_points: int = 3

    def __post_init__(self):
        if not self.cell > 0:
            raise ValueError(f"terrain cell must be positive, got {self.cell}")
        if self.min_points < 1:
            raise ValueError(f"terrain min_points must be at least 1, got {self.min_points}")

    def to_dict(self) -> dict:
        """The parameters by name, as the model and the processing records save them."""
        return asdict(self)


# Parameter sets for the two kinds of scan. The defaults (the paper's values) suit a terrestrial
# scanner: millimetre noise, a few cm between points. An airborne scan has from one to a few dozen
# points per square metre, so the radii and cells grow (--profile auto sizes the cells from the
# density, extractors.scan_kind), its ground is found as the lowest surface, and a crown seen from
# above, smooth in its directions but curved and passed through by the pulses, is vegetation. Heaps
# of many directions there are crowns, not rubble: they do not take over the roofs they touch.
PROFILES = {
    "terrestrial": {},
    "airborne": {
        "preprocess.filter_radius": 3.0, "preprocess.min_neighbours": 1, "preprocess.normal_radius": 3.0,
        "area.cell": 8.0, "area.cell_height": 8.0, "area.min_cell_points": 30,
        "area.ground_method": "surface", "area.ground_extension": False, "area.ground_link": 4.0,
        "area.rough_measure": "curvature", "area.rough_curvature": 0.03, "area.canopy_rough_fraction": 0.6,
        "segment.distance": 1.5, "segment.merge_gap": 1.0, "segment.heap_fraction": 1.0,
        "damage.enabled": False, "terrain.cell": 2.0,
    },
}
STAGES = ("preprocess", "space", "area", "segment", "damage", "kinds", "terrain", "model")


@dataclass(frozen=True)
class ExtractParams:
    """All parameters of the pipeline, one group per stage.

    Examples
    --------
    >>> p = ExtractParams().with_overrides({"area.grid": "2d", "segment.distance": 0.25})
    >>> p.area.major, p.segment.distance, p.preprocess == PreprocessParams()
    (0.2, 0.25, True)
    >>> ExtractParams.from_dict(p.to_dict()).to_dict() == p.to_dict()
    True
    >>> ExtractParams.profile("airborne").area.ground_method
    'surface'
    >>> ExtractParams().with_overrides({"area.cel": 3.0})
    Traceback (most recent call last):
    ...
    ValueError: unknown parameter 'area.cel'
    """

    preprocess: PreprocessParams = field(default_factory=PreprocessParams)
    space: SpaceParams = field(default_factory=SpaceParams)
    area: AreaParams = field(default_factory=AreaParams)
    segment: SegmentParams = field(default_factory=SegmentParams)
    damage: DamageParams = field(default_factory=DamageParams)
    kinds: KindParams = field(default_factory=KindParams)
    terrain: TerrainParams = field(default_factory=TerrainParams)

    def to_dict(self) -> dict:
        """``{"preprocess": {...}, ..., "kinds": {...}}``, each group's ``to_dict()``."""
        return {f.name: getattr(self, f.name).to_dict() for f in fields(self)}

    @classmethod
    def from_dict(cls, d: dict) -> ExtractParams:
        """The parameters of a :meth:`to_dict` dict; groups or names left out keep their defaults."""
        groups = {f.name: f.default_factory for f in fields(cls)}
        unknown = set(d) - set(groups)
        if unknown:
            raise ValueError(f"unknown parameter group(s): {', '.join(sorted(unknown))}")
        out = {}
        for name, factory in groups.items():
            base = factory()
            given = dict(d.get(name, {}))
            valid = {f.name for f in fields(base)}
            bad = set(given) - valid
            if bad:
                raise ValueError(f"unknown {name} parameter(s): {', '.join(sorted(bad))}")
            out[name] = replace(base, **given)
        return cls(**out)

    @classmethod
    def profile(cls, name: str) -> ExtractParams:
        """The parameters of a named profile (see :data:`PROFILES`)."""
        return cls().with_profile(name)

    def with_profile(self, name: str) -> ExtractParams:
        """A copy with the values of the profile ``name`` applied (the terrestrial profile changes none)."""
        if name not in PROFILES:
            raise ValueError(f"unknown profile {name!r}; expected one of {', '.join(PROFILES)}")
        return self.with_overrides(PROFILES[name])

    def with_overrides(self, overrides: dict) -> ExtractParams:
        """A copy with ``{"group.name": value}`` overrides applied."""
        groups = {f.name: getattr(self, f.name) for f in fields(self)}
        for key, value in overrides.items():
            group, _, name = key.partition(".")
            if group not in groups or name not in {f.name for f in fields(groups[group])}:
                raise ValueError(f"unknown parameter {key!r}")
            groups[group] = replace(groups[group], **{name: value})
        return ExtractParams(**groups)

"""The one point-cloud type every reader returns and every stage takes."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

# ASPRS LAS classification codes of the paper's four area classes
ASPRS_UNCLASSIFIED = 0
ASPRS_OTHER = 1
ASPRS_GROUND = 2
ASPRS_VEGETATION = 5
ASPRS_BUILDING = 6
AREA_CODES = {"ground": ASPRS_GROUND, "building": ASPRS_BUILDING, "vegetation": ASPRS_VEGETATION,
              "other": ASPRS_OTHER}


class PointCloudError(ValueError):
    """A cloud that cannot be used: the message names the problem and, where known, the file."""


@dataclass
class PointCloud:
    """Points as world = ``offset`` + ``xyz`` (metres), with optional per-point attributes.

    Keeping a float64 offset apart from the local coordinates keeps UTM-sized
    inputs precise and the local numbers small.

    Attributes
    ----------
    xyz : (n, 3) float64
        Local coordinates in metres.
    offset : (3,) float64
        Added to ``xyz`` to get world coordinates (in the source CRS, metres).
    intensity : (n,) uint16, optional
    rgb : (n, 3) uint16, optional
    classification : (n,) uint8, optional
        ASPRS codes (2 ground, 6 building, 5 vegetation, 1 other).
    instance : (n,) uint32, optional
        Object instance id (0 = none).
    scanner_index : (n,) uint16, optional
        Which of ``scanner_origins`` measured each point.
    scanner_origins : (k, 3) float64, optional
        Scanner positions in local coordinates.
    normals : (n, 3) float32, optional
    return_number, number_of_returns : (n,) uint8, optional
        Which return of its laser pulse a point is, and how many the pulse
        gave (a pulse through a crown returns several times, a roof once).
    nir : (n,) uint16, optional
        Near-infrared reflectance, on the colours' scale (with red: NDVI).
    extra : dict of (n,) arrays
        Other per-point attributes (curvature, planarity, ...).
    crs_wkt : str, optional
        The source's coordinate reference system.
    source : str, optional
        Where the cloud came from (a path).
    unit_factor : float
        Metres per source unit that reading applied (0.3048 for a LAS file in feet).
    processing : dict, optional
        The parameters and statistics of the stage that produced the cloud.

    Examples
    --------
    >>> cloud = PointCloud(np.array([[0.5, 0.25, 1.0], [2.0, 1.0, 0.0]]), offset=[512000.0, 5403000.0, 100.0],
    ...                    classification=np.array([ASPRS_GROUND, ASPRS_BUILDING], np.uint8))
    >>> len(cloud), cloud.world[0].tolist()
    (2, [512000.5, 5403000.25, 101.0])
    >>> cloud.subset(cloud.classification == ASPRS_BUILDING).world.tolist()
    [[512002.0, 5403001.0, 100.0]]
    >>> PointCloud(np.zeros((2, 3)), intensity=np.zeros(3, np.uint16), source="scan.xyz")
    Traceback (most recent call last):
    ...
    extractors.pointcloud.PointCloudError: scan.xyz: intensity has 3 values for 2 points
    """

    xyz: np.ndarray
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    intensity: np.ndarray | None = None
    rgb: np.ndarray | None = None
    classification: np.ndarray | None = None
    instance: np.ndarray | None = None
    scanner_index: np.ndarray | None = None
    scanner_origins: np.ndarray | None = None
    normals: np.ndarray | None = None
    return_number: np.ndarray | None = None
    number_of_returns: np.ndarray | None = None
    nir: np.ndarray | None = None
    extra: dict = field(default_factory=dict)
    crs_wkt: str | None = None
    source: str | None = None
    unit_factor: float = 1.0
    processing: dict | None = None

    PER_POINT = ("intensity", "rgb", "classification", "instance", "scanner_index", "normals",
                 "return_number", "number_of_returns", "nir")

    def __post_init__(self):
        self.xyz = np.ascontiguousarray(self.xyz, dtype=np.float64)
        self.offset = np.asarray(self.offset, dtype=np.float64).reshape(3)
        if self.xyz.ndim != 2 or self.xyz.shape[1] != 3:
            raise PointCloudError(f"{self._where()}coordinates must be an (n, 3) array, got shape {self.xyz.shape}")
        n = len(self.xyz)
        for name in self.PER_POINT:
            v = getattr(self, name)
            if v is not None and len(v) != n:
                raise PointCloudError(f"{self._where()}{name} has {len(v)} values for {n} points")
        for name, v in self.extra.items():
            if len(v) != n:
                raise PointCloudError(f"{self._where()}extra attribute {name!r} has {len(v)} values for {n} points")

    def _where(self) -> str:
        return f"{self.source}: " if self.source else ""

    def __len__(self) -> int:
        return len(self.xyz)

    @property
    def world(self) -> np.ndarray:
        """World coordinates (float64)."""
        return self.xyz + self.offset

    def validate(self) -> PointCloud:
        """Refuse an empty cloud or non-finite coordinates, naming how many and the first."""
        if len(self) == 0:
            raise PointCloudError(f"{self._where()}the cloud is empty")
        bad = ~np.isfinite(self.xyz).all(axis=1)
        if bad.any():
            first = int(np.argmax(bad))
            raise PointCloudError(f"{self._where()}{int(bad.sum())} point(s) have NaN or infinite coordinates "
                                  f"(first: point {first}, {self.xyz[first].tolist()})")
        if not np.isfinite(self.offset).all():
            raise PointCloudError(f"{self._where()}the coordinate offset is not finite: {self.offset.tolist()}")
        return self

    def subset(self, index) -> PointCloud:
        """The points selected by a boolean mask or an index array, with all their attributes."""
        kw = {name: (None if getattr(self, name) is None else getattr(self, name)[index]) for name in self.PER_POINT}
        return replace(self, xyz=self.xyz[index], extra={k: v[index] for k, v in self.extra.items()}, **kw)

    def later_returns(self) -> np.ndarray | None:
        """Points whose pulse returned again after them (``return_number < number_of_returns``): light
        that went on through foliage. None when the source records no returns."""
        if self.return_number is None or self.number_of_returns is None:
            return None
        return np.asarray(self.return_number) < np.asarray(self.number_of_returns)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The smallest and the largest local coordinate on each axis."""
        return self.xyz.min(axis=0), self.xyz.max(axis=0)

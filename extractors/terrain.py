"""The terrain a ground robot drives on: a 2D grid of the ground's height, slope and roughness, and what
stands on each cell.

Per ``cell`` (m) of the horizontal grid:

- **height**: the median height of the cell's ground points;
- **slope**: the steepest slope (degrees) of the least-squares plane through the ground points of the
  cell and its eight neighbours, so that a cell with few points still gets a slope from its
  surroundings (the plane fit of grid_map's slope filter, on a 3 x 3 cell window);
- **roughness**: the RMS distance (m) of the cell's own ground points from that plane;
- **step**: the largest height difference (m) to a neighbouring cell with ground;
- **class**: the area class that stands on the cell. Ground when every point in the cell is ground;
  otherwise building, vegetation or other, whichever holds the most of the cell's points that are not
  ground. Any such point blocks the cell: the paper's pessimistic choice, under which a crown over a road
  closes the road. A cell with no point at all is unknown.

Arrays in, arrays out; :mod:`sss_kb.planning` turns them into a traversability map for a given robot.
The semantic model and the knowledge base keep the grid as a CoverageJSON coverage (the OGC community
standard for gridded data, media type ``application/prs.coverage+json``): :meth:`TerrainGrid.coverage`
and :meth:`TerrainGrid.from_coverage`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .pointcloud import ASPRS_BUILDING, ASPRS_GROUND, ASPRS_OTHER, ASPRS_VEGETATION

GROUND, BUILDING, VEGETATION, OTHER, UNKNOWN = 0, 1, 2, 3, 4
TERRAIN_CLASSES = ("ground", "building", "vegetation", "other", "unknown")
_CLASS_OF_CODE = {ASPRS_GROUND: GROUND, ASPRS_BUILDING: BUILDING, ASPRS_VEGETATION: VEGETATION,
                  ASPRS_OTHER: OTHER}
MAX_CELLS = 25_000_000   # a 5 km x 5 km site at 1 m
COVERAGE_MEDIA_TYPE = "application/prs.coverage+json"
_SSS = "https://w3id.org/sss/ontology#"
# CoverageJSON parameters: (attribute, unit symbol, decimals, label)
_QUANTITIES = (("height", "m", 3, "ground height: the median height of the cell's ground points"),
               ("slope_deg", "deg", 2, "ground slope: the steepest slope of the plane through the 3 x 3 window"),
               ("roughness", "m", 3, "roughness: RMS distance of the cell's ground points from that plane"),
               ("step", "m", 3, "step: the largest height difference to a neighbouring cell"))
# the area classes' individuals, and the space status unknown: a cell with no point may hide anything
_CATEGORIES = ("GroundArea", "BuildingArea", "VegetationArea", "OtherArea", "Unknown")


@dataclass
class TerrainGrid:
    """The terrain on a horizontal grid; row ``i`` is y, column ``j`` is x.

    Attributes
    ----------
    origin : (2,) float array
        The (x, y) of the grid's lower-left corner, m.
    cell : float
        Edge of a cell, m.
    height, slope_deg, roughness, step : (ny, nx) float arrays
        See the module; NaN where the cell (or, for the slope, its window) holds too few ground points.
    classes : (ny, nx) int8 array
        :data:`TERRAIN_CLASSES` index of each cell.
    ground_points : (ny, nx) int array
        Ground points in each cell.
    crs : str or None
        IRI of the coordinate reference system, when the grid came from a coverage that names one.
    """

    origin: np.ndarray
    cell: float
    height: np.ndarray
    slope_deg: np.ndarray
    roughness: np.ndarray
    step: np.ndarray
    classes: np.ndarray
    ground_points: np.ndarray
    crs: str | None = None

    @property
    def shape(self) -> tuple[int, int]:
        return self.classes.shape

    def tally(self) -> dict[str, int]:
        """Cells of each class, by :data:`TERRAIN_CLASSES` name."""
        counts = np.bincount(self.classes.ravel(), minlength=len(TERRAIN_CLASSES))
        return {name: int(n) for name, n in zip(TERRAIN_CLASSES, counts, strict=True)}

    def cell_of(self, xy) -> tuple[int, int]:
        """The (row, column) of the cell holding the point ``xy``; ValueError when it is off the grid."""
        x, y = float(xy[0]), float(xy[1])
        j, i = int(np.floor((x - self.origin[0]) / self.cell)), int(np.floor((y - self.origin[1]) / self.cell))
        if not (0 <= i < self.shape[0] and 0 <= j < self.shape[1]):
            ny, nx = self.shape
            x1, y1 = self.origin + self.cell * np.array([nx, ny])
            raise ValueError(f"({x:g}, {y:g}) lies off the terrain grid, which spans x {self.origin[0]:g} to {x1:g} "
                             f"and y {self.origin[1]:g} to {y1:g}")
        return i, j

    def centre(self, i: int, j: int) -> np.ndarray:
        """The (x, y) of the centre of cell (``i``, ``j``)."""
        return self.origin + self.cell * (np.array([j, i], float) + 0.5)

    def coverage(self, offset=(0.0, 0.0, 0.0), crs: str | None = None) -> dict:
        """The grid as a CoverageJSON ``Coverage`` (a ``Grid`` domain of cell centres), shifted by ``offset``.

        Parameters
        ----------
        offset : (3,) floats, optional
            Added to the grid's x, y and heights: a cloud's offset, for world coordinates.
        crs : str, optional
            IRI of the coordinate reference system, the ``id`` of the domain's referencing system (by
            default the grid's own).

        Returns
        -------
        coverage : dict
            JSON-ready; NaN is ``null``. Parameters ``height``, ``slope``, ``roughness``, ``step`` (floats),
            ``groundPoints`` (integers) and ``class`` (categories: the area classes and unknown).

        Examples
        --------
        >>> xy = np.mgrid[0:4:0.25, 0:3:0.25].reshape(2, -1).T
        >>> t = terrain_grid(np.c_[xy, 0.1 * xy[:, 0]], np.full(len(xy), 2))
        >>> cov = t.coverage(offset=(1000, 2000, 50))
        >>> cov["domain"]["axes"]["x"], cov["ranges"]["height"]["shape"]
        ({'start': 1000.5, 'stop': 1003.5, 'num': 4}, [3, 4])
        >>> back = TerrainGrid.from_coverage(cov)
        >>> back.origin.tolist(), bool(np.allclose(back.height, t.height + 50, atol=1e-3))
        ([1000.0, 2000.0], True)
        """
        off = np.asarray(offset, dtype=float)
        crs = crs or self.crs
        ny, nx = self.shape
        x0, y0 = self.origin + off[:2] + 0.5 * self.cell
        system = {"type": "ProjectedCRS"} if crs is None else {"type": "ProjectedCRS", "id": crs}
        axes = {"x": {"start": _r(x0), "stop": _r(x0 + (nx - 1) * self.cell), "num": int(nx)},
                "y": {"start": _r(y0), "stop": _r(y0 + (ny - 1) * self.cell), "num": int(ny)}}
        params, ranges = {}, {}

        def grid(values, dtype):
            return {"type": "NdArray", "dataType": dtype, "axisNames": ["y", "x"], "shape": [int(ny), int(nx)],
                    "values": values}

        for attr, unit, decimals, label in _QUANTITIES:
            name = attr.removesuffix("_deg")
            values = getattr(self, attr) + (off[2] if attr == "height" else 0.0)
            params[name] = {"type": "Parameter", "unit": {"symbol": unit},
                            "observedProperty": {"label": {"en": label}}}
            rounded = np.round(values, decimals).ravel()
            ranges[name] = grid([None if np.isnan(v) else float(v) for v in rounded.tolist()], "float")
        params["groundPoints"] = {"type": "Parameter", "unit": {"symbol": "1"},
                                  "observedProperty": {"label": {"en": "ground points in the cell"}}}
        ranges["groundPoints"] = grid(self.ground_points.ravel().astype(int).tolist(), "integer")
        categories = [{"id": f"{_SSS}{c}", "label": {"en": n}} for c, n in zip(_CATEGORIES, TERRAIN_CLASSES,
                                                                                  strict=True)]
        params["class"] = {"type": "Parameter",
                           "observedProperty": {"label": {"en": "what stands on the cell"}, "categories": categories},
                           "categoryEncoding": {c["id"]: k for k, c in enumerate(categories)}}
        ranges["class"] = grid(self.classes.ravel().astype(int).tolist(), "integer")
        return {"@context": ["https://covjson.org/context.jsonld", {"sss": _SSS}], "type": "Coverage",
                "domain": {"type": "Domain", "domainType": "Grid", "axes": axes,
                           "referencing": [{"coordinates": ["x", "y"], "system": system}]},
                "parameters": params, "ranges": ranges, "sss:cellSize": self.cell}

    @classmethod
    def from_coverage(cls, coverage: dict) -> TerrainGrid:
        """The grid of a :meth:`coverage` document; ValueError naming what is missing or inconsistent."""
        try:
            axes = coverage["domain"]["axes"]
            nx, ny = int(axes["x"]["num"]), int(axes["y"]["num"])
            cell = float(coverage["sss:cellSize"])
            origin = np.array([axes["x"]["start"], axes["y"]["start"]], dtype=float) - 0.5 * cell
            ranges = coverage["ranges"]

            def grid(name, dtype):
                r = ranges[name]
                if list(r["shape"]) != [ny, nx] or len(r["values"]) != nx * ny:
                    raise ValueError(f"its {name} range has shape {r['shape']} and {len(r['values'])} values, "
                                     f"not the domain's {ny} x {nx}")
                return np.array([np.nan if v is None else v for v in r["values"]], dtype=dtype).reshape(ny, nx)

            quantities = {attr: grid(attr.removesuffix("_deg"), float) for attr, *_ in _QUANTITIES}
            systems = coverage["domain"].get("referencing") or [{}]
            return cls(origin=origin, cell=cell, classes=grid("class", np.int8),
                       ground_points=grid("groundPoints", np.int64), crs=systems[0].get("system", {}).get("id"),
                       **quantities)
        except (KeyError, TypeError, IndexError) as exc:
            raise ValueError(f"not a terrain coverage: {exc!r} is missing or malformed") from None


def terrain_grid(xyz: np.ndarray, codes: np.ndarray, *, cell: float = 1.0, min_points: int = 3,
                 anchor=(0.0, 0.0)) -> TerrainGrid:
    """The terrain grid of labelled points.

    Parameters
    ----------
    xyz : (N, 3) float array
        Point coordinates, m.
    codes : (N,) int array
        Each point's ASPRS code (2 ground, 6 building, 5 vegetation, 1 other), as the area stage gives.
    cell : float, optional
        Edge of a grid cell, m.
    min_points : int, optional
        Fewest ground points a cell needs for a height, and its 3 x 3 window for a slope.
    anchor : (2,) floats, optional
        The grid's lines fall on ``anchor + k * cell``: minus a cloud's offset puts them on multiples of
        ``cell`` in world coordinates.

    Returns
    -------
    TerrainGrid

    Examples
    --------
    >>> xy = np.mgrid[0:10:0.25, 0:10:0.25].reshape(2, -1).T
    >>> ramp = np.c_[xy, 0.5 * xy[:, 0]]               # rises 1 m in 2 m along x: 26.6 degrees
    >>> t = terrain_grid(ramp, np.full(len(ramp), 2))
    >>> round(float(np.nanmedian(t.slope_deg)), 1), t.shape
    (26.6, (10, 10))
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    codes = np.asarray(codes)
    if xyz.ndim != 2 or xyz.shape[1] != 3 or len(xyz) != len(codes):
        raise ValueError(f"terrain needs (N, 3) points and N codes, got {xyz.shape} and {codes.shape}")
    if not cell > 0:
        raise ValueError(f"terrain cell must be positive, got {cell}")
    if not len(xyz):
        raise ValueError("terrain needs points: the cloud is empty")
    anchor = np.asarray(anchor, dtype=float)
    origin = anchor + np.floor((xyz[:, :2].min(axis=0) - anchor) / cell) * cell
    ij = np.floor((xyz[:, :2] - origin) / cell).astype(np.int64)
    nx, ny = ij.max(axis=0) + 1
    if nx * ny > MAX_CELLS:
        raise ValueError(f"a terrain grid of {nx} x {ny} cells of {cell:g} m is too large; use a larger cell")
    flat = ij[:, 1] * nx + ij[:, 0]
    n_cells = int(nx * ny)

    is_ground = codes == ASPRS_GROUND
    classes = _cell_classes(flat, codes, is_ground, n_cells).reshape(ny, nx)

    g = xyz[is_ground]
    gf = flat[is_ground]
    count = np.bincount(gf, minlength=n_cells).reshape(ny, nx)
    height = np.full(n_cells, np.nan)
    if len(g):
        key = np.lexsort((g[:, 2], gf))   # by cell, then by height: the median is the middle of each run
        cells, zs = gf[key], g[key, 2]
        starts = np.searchsorted(cells, np.arange(n_cells))
        ends = np.searchsorted(cells, np.arange(n_cells), side="right")
        has = ends > starts
        mid_lo = (starts + (ends - starts - 1) // 2)[has]
        mid_hi = (starts + (ends - starts) // 2)[has]
        height[has] = 0.5 * (zs[mid_lo] + zs[mid_hi])
    height = height.reshape(ny, nx)
    height[count < min_points] = np.nan

    slope, rough = _plane_fit(g, gf, origin, cell, ny, nx, min_points)
    step = _steps(height)
    return TerrainGrid(origin=origin, cell=float(cell), height=height, slope_deg=slope, roughness=rough, step=step,
                       classes=classes.astype(np.int8), ground_points=count)


def mosaic(grids: list[TerrainGrid]) -> TerrainGrid:
    """One grid over several scans' grids of a site: each later grid's cells with points replace the earlier.

    Parameters
    ----------
    grids : list of TerrainGrid
        Oldest first, with one cell size and lines that line up (as the terrain stage aligns them).

    Returns
    -------
    TerrainGrid
        Spanning them all; a cell none of them saw is unknown.

    Examples
    --------
    >>> a = terrain_grid(np.array([[0.5, 0.5, 0.0], [1.5, 0.5, 0.0]] * 3), np.full(6, 2), min_points=1)
    >>> b = terrain_grid(np.array([[1.5, 0.5, 9.0], [3.5, 1.5, 9.0]]), np.array([6, 2]), min_points=1)
    >>> m = mosaic([a, b])
    >>> m.shape, m.classes.tolist()
    ((2, 4), [[0, 1, 4, 4], [4, 4, 4, 0]])
    """
    if not grids:
        raise ValueError("a mosaic needs at least one terrain grid")
    cell = grids[0].cell
    if any(abs(g.cell - cell) > 1e-9 for g in grids):
        raise ValueError(f"terrain grids of cells {sorted({g.cell for g in grids})} m cannot be joined; "
                         f"extract the scans with one terrain cell")
    lo = np.min([g.origin for g in grids], axis=0)
    hi = np.max([g.origin + cell * np.array(g.shape[::-1]) for g in grids], axis=0)
    nx, ny = np.round((hi - lo) / cell).astype(int)
    if nx * ny > MAX_CELLS:
        raise ValueError(f"the scans' terrain spans {nx} x {ny} cells of {cell:g} m, more than {MAX_CELLS:,}")
    out = TerrainGrid(origin=lo, cell=cell, height=np.full((ny, nx), np.nan), slope_deg=np.full((ny, nx), np.nan),
                      roughness=np.full((ny, nx), np.nan), step=np.full((ny, nx), np.nan),
                      classes=np.full((ny, nx), UNKNOWN, np.int8), ground_points=np.zeros((ny, nx), np.int64),
                      crs=grids[-1].crs)
    for g in grids:
        shift = (g.origin - lo) / cell
        if np.abs(shift - np.round(shift)).max() > 1e-6:
            raise ValueError(f"a terrain grid at ({g.origin[0]:g}, {g.origin[1]:g}) does not line up with the "
                             f"others' {cell:g} m cells")
        j0, i0 = np.round(shift).astype(int)
        h, w = g.shape
        seen = g.classes != UNKNOWN
        for name in ("classes", "ground_points"):
            getattr(out, name)[i0:i0 + h, j0:j0 + w][seen] = getattr(g, name)[seen]
        for name in ("height", "slope_deg", "roughness"):
            values, window = getattr(g, name), getattr(out, name)[i0:i0 + h, j0:j0 + w]
            # what the later scan saw replaces; a slope it has only from a window's neighbours fills a gap
            take = seen | (np.isfinite(values) & np.isnan(window))
            window[take] = values[take]
    out.step = _steps(out.height)   # across the seams too
    return out


def _cell_classes(flat, codes, is_ground, n_cells):
    """Ground where every point of the cell is ground, else the most common class of its other points;
    unknown without points."""
    classes = np.full(n_cells, UNKNOWN, dtype=np.int64)
    occupied = np.bincount(flat, minlength=n_cells) > 0
    classes[occupied] = GROUND
    others = ~is_ground
    if others.any():
        lut = np.full(256, OTHER, dtype=np.int64)   # an ASPRS code the area stage does not give counts as other
        for code, k in _CLASS_OF_CODE.items():
            lut[code] = k
        votes = np.zeros((n_cells, 3), dtype=np.int64)   # building, vegetation, other
        np.add.at(votes, (flat[others], lut[codes[others].astype(np.int64) & 255] - 1), 1)
        blocked = votes.sum(axis=1) > 0
        classes[blocked] = votes[blocked].argmax(axis=1) + 1
    return classes


def _plane_fit(g, gf, origin, cell, ny, nx, min_points):
    """Slope (degrees) of the plane through each 3 x 3 window's ground points, and the RMS distance of the
    cell's own points from it. Sums of moments, centred on each cell, so that one solve per cell suffices."""
    n_cells = ny * nx
    if not len(g):
        return np.full((ny, nx), np.nan), np.full((ny, nx), np.nan)
    # coordinates relative to the centre of each point's own cell, so that the window's sums shift exactly
    jj, ii = gf % nx, gf // nx
    u = g[:, 0] - (origin[0] + (jj + 0.5) * cell)
    v = g[:, 1] - (origin[1] + (ii + 0.5) * cell)
    w = g[:, 2]
    sums = {name: np.bincount(gf, weights=val, minlength=n_cells).reshape(ny, nx)
            for name, val in (("n", np.ones_like(u)), ("u", u), ("v", v), ("w", w), ("uu", u * u), ("vv", v * v),
                              ("uv", u * v), ("uw", u * w), ("vw", v * w))}
    # a neighbour's point at offset (du, dv) from its own centre lies at (du + a, dv + b) from ours
    win = {k: np.zeros((ny, nx)) for k in sums}
    padded = {k: np.pad(s, 1) for k, s in sums.items()}
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            a, b = dj * cell, di * cell
            s = {k: p[1 + di:1 + di + ny, 1 + dj:1 + dj + nx] for k, p in padded.items()}
            win["n"] += s["n"]
            win["u"] += s["u"] + a * s["n"]
            win["v"] += s["v"] + b * s["n"]
            win["w"] += s["w"]
            win["uu"] += s["uu"] + 2 * a * s["u"] + a * a * s["n"]
            win["vv"] += s["vv"] + 2 * b * s["v"] + b * b * s["n"]
            win["uv"] += s["uv"] + a * s["v"] + b * s["u"] + a * b * s["n"]
            win["uw"] += s["uw"] + a * s["w"]
            win["vw"] += s["vw"] + b * s["w"]
    ok = win["n"] >= max(min_points, 3)
    m = np.stack([np.stack([win["uu"], win["uv"], win["u"]], -1),
                  np.stack([win["uv"], win["vv"], win["v"]], -1),
                  np.stack([win["u"], win["v"], win["n"]], -1)], -2)[ok]
    r = np.stack([win["uw"], win["vw"], win["w"]], -1)[ok]
    det = np.linalg.det(m)
    good = np.abs(det) > 1e-9 * np.maximum(1.0, np.abs(m).max(axis=(1, 2))) ** 3
    coef = np.full((len(m), 3), np.nan)
    if good.any():
        coef[good] = np.linalg.solve(m[good], r[good][..., None])[..., 0]
    slope = np.full((ny, nx), np.nan)
    slope[ok] = np.degrees(np.arctan(np.hypot(coef[:, 0], coef[:, 1])))
    # the cell's own points against the window's plane z = p u + q v + c (u, v from the cell's centre),
    # point by point: the expanded sum of squares loses the residual to cancellation on steep cells
    p, q, c = (np.full(n_cells, np.nan) for _ in range(3))
    p[ok.ravel()], q[ok.ravel()], c[ok.ravel()] = coef[:, 0], coef[:, 1], coef[:, 2]
    residual = w - (p[gf] * u + q[gf] * v + c[gf])
    n = sums["n"]
    sq = np.bincount(gf, weights=residual * residual, minlength=n_cells).reshape(ny, nx)
    with np.errstate(invalid="ignore", divide="ignore"):
        rough = np.where(n > 0, np.sqrt(sq / np.where(n > 0, n, 1)), np.nan)
    return slope, rough


def _steps(height: np.ndarray) -> np.ndarray:
    """The largest height difference to any of the 8 neighbours with a height."""
    ny, nx = height.shape
    p = np.pad(height, 1, constant_values=np.nan)
    step = np.full((ny, nx), np.nan)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di == dj == 0:
                continue
            d = np.abs(p[1 + di:1 + di + ny, 1 + dj:1 + dj + nx] - height)
            step = np.fmax(step, d)
    return step


def _r(v: float) -> float:
    return round(float(v), 6)

"""Space classification: the scene cut into cubes, each free, dangerous, attention needed or unknown.

The paper's rules, for UAV operators, on cubes of ``cell`` metres (10 m):

- **free**: the cell holds no points;
- **dangerous**: it holds more than ``dangerous_points`` points and is not
  attention needed (with the default 0, every such occupied cell; an
  occupied cell with fewer points is attention needed);
- **attention needed**: it touches a free cell (across a face), holds fewer
  than ``attention_max_points`` points, and those points fill at most
  ``attention_max_fill`` of its volume, measured as the fraction of its
  ``fill_divisions``^3 sub-voxels that hold a point (a cable crossing a 10 m
  cell fills about 1 % of it, a wall about 10 %);
- **unknown**: it would be free, but its centre lies farther than half the
  scanner's maximum range from every scanner origin, where a small object may
  return no point at all.

One addition: an empty cell below the lowest occupied cell of its column is
unknown, not free. It lies under the terrain (or under rubble), where no
scanner looks and no UAV flies. Without scanner origins the range rule is
skipped.

The grid covers the points and the scanner origins, plus one cell on every
side, so every occupied cell has all six face neighbours.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from .grid import bounds
from .params import SpaceParams

FREE, DANGEROUS, ATTENTION_NEEDED, UNKNOWN = 0, 1, 2, 3
STATUS_NAMES = ("free", "dangerous", "attention_needed", "unknown")
# cells in the space grid at most: each holds a count, a fill and its sub-voxel bits in memory
MAX_CELLS = 50_000_000


@dataclass
class SpaceGrid:
    """Per-cell results on a regular grid; cell (i, j, k) spans origin + cell * [i, i+1) x ..."""

    origin: np.ndarray     # (3,) local metres
    cell: float
    count: np.ndarray      # (nx, ny, nz) int64 points per cell
    fill: np.ndarray       # (nx, ny, nz) float32 occupied sub-voxel fraction
    status: np.ndarray     # (nx, ny, nz) uint8: FREE, DANGEROUS, ATTENTION_NEEDED, UNKNOWN

    @property
    def shape(self) -> tuple:
        return self.status.shape

    def cell_bounds(self, index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corner of the cell at ``index`` (i, j, k)."""
        lo = self.origin + np.asarray(index) * self.cell
        return lo, lo + self.cell

    def tally(self) -> dict:
        """Number of cells of each status, by name (:data:`STATUS_NAMES`)."""
        return {name: int((self.status == code).sum()) for code, name in enumerate(STATUS_NAMES)}


@nb.njit(cache=True)
def _count_and_fill(xyz, origin, cell, shape, div, count, bits):
    words = bits.shape[3]
    sub = cell / div
    for i in range(xyz.shape[0]):
        fx = (xyz[i, 0] - origin[0]) / cell
        fy = (xyz[i, 1] - origin[1]) / cell
        fz = (xyz[i, 2] - origin[2]) / cell
        cx = min(max(int(fx), 0), shape[0] - 1)
        cy = min(max(int(fy), 0), shape[1] - 1)
        cz = min(max(int(fz), 0), shape[2] - 1)
        count[cx, cy, cz] += 1
        sx = min(max(int((xyz[i, 0] - origin[0] - cx * cell) / sub), 0), div - 1)
        sy = min(max(int((xyz[i, 1] - origin[1] - cy * cell) / sub), 0), div - 1)
        sz = min(max(int((xyz[i, 2] - origin[2] - cz * cell) / sub), 0), div - 1)
        b = (sx * div + sy) * div + sz
        w = b >> 6
        if w < words:
            bits[cx, cy, cz, w] |= np.uint64(1) << np.uint64(b & 63)


@nb.njit(cache=True)
def _popcount64(v):
    v = v - ((v >> np.uint64(1)) & np.uint64(0x5555555555555555))
    v = (v & np.uint64(0x3333333333333333)) + ((v >> np.uint64(2)) & np.uint64(0x3333333333333333))
    v = (v + (v >> np.uint64(4))) & np.uint64(0x0F0F0F0F0F0F0F0F)
    return int((v * np.uint64(0x0101010101010101)) >> np.uint64(56))


@nb.njit(cache=True)
def _fill(bits, div, out):
    total = div * div * div
    nx, ny, nz, words = bits.shape
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                s = 0
                for w in range(words):
                    s += _popcount64(bits[i, j, k, w])
                out[i, j, k] = s / total


def classify_space(xyz: np.ndarray, origins: np.ndarray | None = None,
                   params: SpaceParams | None = None) -> SpaceGrid:
    """Classify the space around a cloud into free, dangerous, attention-needed and unknown cells.

    Parameters
    ----------
    xyz : (N, 3) float array
        Point coordinates in local metres.
    origins : (S, 3) float array, optional
        Scanner origins in the same frame; without them no cell is unknown by range.
    params : SpaceParams, optional
        The cell edge, the point counts and fill of the rules, the scanner's range; the
        defaults are the paper's.

    Returns
    -------
    grid : SpaceGrid
        The cubes over the points and origins, one cell more on every side: per cell its
        point count, the fraction of its sub-voxels that hold a point, and its status
        (FREE, DANGEROUS, ATTENTION_NEEDED or UNKNOWN).

    Examples
    --------
    >>> wall = np.c_[np.zeros(5000), np.random.default_rng(0).uniform(0, 9, (5000, 2))]
    >>> g = classify_space(wall, origins=np.array([[5.0, 5.0, 1.0]]))
    >>> g.tally()["dangerous"], g.tally()["attention_needed"]
    (1, 0)
    """
    p = params or SpaceParams()
    xyz = np.ascontiguousarray(xyz, dtype=np.float64)
    if xyz.ndim != 2 or xyz.shape[1] != 3 or len(xyz) == 0:
        raise ValueError(f"space classification needs an (n, 3) cloud with points, got shape {xyz.shape}")
    if not np.isfinite(xyz).all():
        raise ValueError("space classification: the cloud holds NaN or infinite coordinates")
    o = None if origins is None or not len(origins) else np.asarray(origins, float).reshape(-1, 3)
    lo, shape = _grid_over(xyz, o, p.cell)
    count, fill = _count_and_fill_cells(xyz, lo, shape, p)
    return SpaceGrid(lo, float(p.cell), count, fill, _status(count, fill, lo, o, p))


def _grid_over(xyz, origins, cell):
    """Origin and shape of the grid of ``cell`` cubes over the points and origins, one cell more
    on every side."""
    lo, hi = bounds(xyz)
    if origins is not None:
        lo, hi = np.minimum(lo, origins.min(axis=0)), np.maximum(hi, origins.max(axis=0))
    lo = np.floor(lo / cell) * cell - cell
    hi = np.floor(hi / cell) * cell + 2 * cell
    shape = np.round((hi - lo) / cell).astype(np.int64)
    if int(np.prod(shape)) > MAX_CELLS:
        raise ValueError(f"space grid of {tuple(shape)} cells of {cell} m is too large; use a larger cell")
    return lo, shape


def _count_and_fill_cells(xyz, lo, shape, p):
    """Points per cell, and the fraction of its ``fill_divisions``^3 sub-voxels that hold one."""
    div = p.fill_divisions
    words = (div ** 3 + 63) // 64
    count = np.zeros(tuple(shape), dtype=np.int64)
    bits = np.zeros(tuple(shape) + (words,), dtype=np.uint64)
    _count_and_fill(xyz, lo, float(p.cell), shape, div, count, bits)
    fill = np.empty(tuple(shape), dtype=np.float32)
    _fill(bits, div, fill)
    return count, fill


def _touches_free(free):
    """Cells with a free neighbour across a face."""
    touches = np.zeros_like(free)
    for axis in range(3):
        touches[tuple(slice(1, None) if a == axis else slice(None) for a in range(3))] |= \
            free[tuple(slice(None, -1) if a == axis else slice(None) for a in range(3))]
        touches[tuple(slice(None, -1) if a == axis else slice(None) for a in range(3))] |= \
            free[tuple(slice(1, None) if a == axis else slice(None) for a in range(3))]
    return touches


def _status(count, fill, lo, origins, p):
    """The status of each cell by the rules of the module docstring."""
    shape = count.shape
    empty = count == 0
    status = np.full(shape, DANGEROUS, dtype=np.uint8)
    status[empty] = FREE
    # under the terrain: empty cells below the lowest occupied cell of their column
    occupied_any = ~empty
    has = occupied_any.any(axis=2)
    lowest = np.where(has, occupied_any.argmax(axis=2), 0)
    k = np.arange(shape[2])[None, None, :]
    status[empty & has[:, :, None] & (k < lowest[:, :, None])] = UNKNOWN
    if origins is not None:
        centres = [lo[a] + (np.arange(shape[a]) + 0.5) * p.cell for a in range(3)]
        cx, cy, cz = np.meshgrid(*centres, indexing="ij")
        d2 = np.full(shape, np.inf)
        for o in origins:
            d2 = np.minimum(d2, (cx - o[0]) ** 2 + (cy - o[1]) ** 2 + (cz - o[2]) ** 2)
        status[(status == FREE) & (d2 > (p.max_range / 2) ** 2)] = UNKNOWN
    # attention needed: touches a free cell across a face, few points, little volume filled
    attention = (~empty & _touches_free(status == FREE) & (count < p.attention_max_points)
                 & (fill <= p.attention_max_fill))
    status[attention] = ATTENTION_NEEDED
    # occupied but too few points to be dangerous: something small is there
    status[~empty & ~attention & (count <= p.dangerous_points)] = ATTENTION_NEEDED
    return status

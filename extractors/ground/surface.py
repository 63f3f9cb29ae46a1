"""The ground as the lowest smooth surface, for airborne scans and steep built-up slopes.

There normals alone do not tell a roof from a hillside. The minimum-elevation
grid is opened progressively with disks of growing radius and a slope limit
(the idea of Pingel et al. 2013, SMRF); what the openings cut is an object,
and the ground is the points near the surface interpolated from the rest.
"""

from __future__ import annotations

import math

import numpy as np

RIM = 3   # cells: the valid cells this near a hole are the ones its interpolation reads


def _inpaint(z: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Fill the invalid cells of a grid: linear interpolation inside the valid cells' hull, nearest outside.

    Only the valid cells within :data:`RIM` cells of a hole are triangulated: a hole's triangles join the
    cells around it, and triangulating the whole grid would be most of an airborne extraction's time.
    """
    if valid.all() or not valid.any():
        return z
    from scipy import ndimage
    from scipy.interpolate import griddata

    rim = valid & ndimage.binary_dilation(~valid, structure=np.ones((3, 3), bool), iterations=RIM)
    known = np.argwhere(rim)
    holes = np.argwhere(~valid)
    out = z.copy()
    try:
        lin = griddata(known, z[rim], holes, method="linear")
    except (ValueError, RuntimeError):   # too few rim cells, or all in one line: the whole grid's then
        lin = griddata(np.argwhere(valid), z[valid], holes, method="linear")
    if np.isnan(lin).any():
        _, (ii, jj) = ndimage.distance_transform_edt(~valid, return_indices=True)
        near = z[ii, jj][~valid]
        lin = np.where(np.isnan(lin), near, lin)
    out[~valid] = lin
    return out


def _disk(r: int) -> np.ndarray:
    y, x = np.ogrid[-r:r + 1, -r:r + 1]
    return x * x + y * y <= r * r


def _erode_disk(z: np.ndarray, r: int) -> np.ndarray:
    """Grey erosion with the disk of radius r (as ``_disk``), edges reflected as scipy.ndimage does.

    The disk is its chords: the row ``dy`` away from the centre is ``2 h + 1`` cells wide, with
    ``h = isqrt(r^2 - dy^2)``. The minimum over a chord of half-width ``h + 1`` is the smaller of
    the half-width ``h`` minima one cell to either side (and the centre, from ``h`` = 0), so the
    rows are taken from the outer
    chords in (``h`` grows) while one array of minima widens a cell at a time: about 3 r array
    minima for the whole disk, each over the grid, instead of a 1D filter per chord.
    """
    n, m = z.shape
    # reflected by r on every side (numpy's "symmetric" is scipy's "reflect": d c b a | a b c d)
    padded = np.pad(z, r, mode="symmetric")
    out = np.full_like(z, np.inf)
    # the minimum over [x - h, x + h] along each row for the current h, and the next one's buffer;
    # their first and last h columns go stale, and are never read
    widened, spare = padded, np.empty_like(padded)
    h = 0
    for dy in sorted(range(-r, r + 1), key=abs, reverse=True):
        need = math.isqrt(r * r - dy * dy)
        while h < need:
            np.minimum(widened[:, :-2], widened[:, 2:], out=spare[:, 1:-1])
            if h == 0:      # the half-width 0 minima one cell to either side leave out the centre
                np.minimum(spare[:, 1:-1], widened[:, 1:-1], out=spare[:, 1:-1])
            widened, spare = spare, widened
            h += 1
        np.minimum(out, widened[r + dy:r + dy + n, r:r + m], out=out)
    return out


def open_disk(z: np.ndarray, r: int) -> np.ndarray:
    """Grey opening with the disk of radius ``r`` cells, edges reflected.

    Equal to ``ndimage.grey_opening`` with the ``_disk(r)`` footprint wherever
    the disk fits in the grid; where it does not, scipy's result changes from
    call to call (it reads past the array), this one does not.

    Parameters
    ----------
    z : (M, N) float array
        A grid of heights.
    r : int
        Radius of the disk, cells.

    Returns
    -------
    opened : (M, N) float array
        The opening: at each cell, the highest of the minima of ``z`` over the
        disks that hold the cell.

    Examples
    --------
    Of a 3 x 3 plateau, the disk of radius 1 (a cross) keeps the cross that fits:

    >>> z = np.zeros((5, 5))
    >>> z[1:4, 1:4] = 1.0
    >>> open_disk(z, 1).astype(int)
    array([[0, 0, 0, 0, 0],
           [0, 0, 1, 0, 0],
           [0, 1, 1, 1, 0],
           [0, 0, 1, 0, 0],
           [0, 0, 0, 0, 0]])
    """
    return -_erode_disk(-_erode_disk(z, r), r)


def _lowest_surface(xyz: np.ndarray, lo: np.ndarray, cell: float, slope: float, window: float):
    """The ground surface and its slope at each point, on the grid of ``cell`` starting at ``lo`` (x, y)."""
    from scipy import ndimage

    ij = np.floor((xyz[:, :2] - lo) / cell).astype(np.int64)
    shape = tuple(ij.max(axis=0) + 1)
    if shape[0] * shape[1] > 50_000_000:
        raise ValueError(f"surface grid of {shape} cells of {cell} m is too large; use a larger cell")
    zmin = np.full(shape, np.inf)
    np.minimum.at(zmin, (ij[:, 0], ij[:, 1]), xyz[:, 2])
    valid = np.isfinite(zmin)
    zmin = _inpaint(np.where(valid, zmin, 0.0), valid)
    surf = zmin
    objects = np.zeros(shape, dtype=bool)
    for r in range(1, int(math.ceil(window / cell)) + 1):
        opened = open_disk(surf, r)
        objects |= (surf - opened) > slope * r * cell
        surf = opened
    keep = valid & ~objects
    if not keep.any():
        return None
    ground = _inpaint(np.where(keep, zmin, 0.0), keep)
    gy, gx = np.gradient(ground, cell)
    local_slope = np.hypot(gx, gy)
    coords = ((xyz[:, :2] - lo) / cell - 0.5).T
    return (ndimage.map_coordinates(ground, coords, order=1, mode="nearest"),
            ndimage.map_coordinates(local_slope, coords, order=1, mode="nearest"))


def surface_ground(xyz: np.ndarray, *, cell: float = 1.0, slope: float = 0.15, window: float = 24.0,
                   threshold: float = 0.3, slope_scale: float = 1.5, phases: int = 3) -> np.ndarray:
    """The ground as the points near the lowest smooth surface.

    The minimum elevation per ``cell`` is opened with disks of growing radius
    up to ``window`` (m, the largest building); a cell that drops by more than
    ``slope`` times the radius is an object. The ground surface is
    interpolated from the remaining cells. Where the grid starts decides which
    points share a cell, and so moves the result (``bench/extract.py``, ISPRS
    sample 11 over 9 grid starts: total error 8.3 to 9.3 % on one grid, 8.1 to
    8.6 % with 3 x 3 phases): the surface is the mean of those found on
    ``phases`` x ``phases`` grids shifted by 1/``phases`` of a cell in x and y.

    Parameters
    ----------
    xyz : (N, 3) float array
        Point coordinates in metres.
    cell : float, optional
        Edge of the grid cells, m.
    slope : float, optional
        Slope limit of the opening, m per m.
    window : float, optional
        Largest radius of the opening, m: the largest building.
    threshold : float, optional
        Height above the surface (m) still ground on flat terrain.
    slope_scale : float, optional
        Extra height allowed per unit of local slope, m per m.
    phases : int, optional
        Grids per axis, each shifted by 1/``phases`` of a cell (1: one grid).

    Returns
    -------
    ground : (N,) bool array
        Points within ``threshold + slope_scale * local slope`` above the surface.

    Examples
    --------
    >>> xy = np.mgrid[0:10:0.5, 0:10:0.5].reshape(2, -1).T
    >>> house = (np.abs(xy - 5) < 2).all(axis=1)
    >>> ground = surface_ground(np.c_[xy, np.where(house, 3.0, 0.0)], window=6.0)
    >>> bool(ground[~house].all()), bool(ground[house].any())
    (True, False)
    """
    if not cell > 0 or not window > 0:
        raise ValueError(f"surface cell and window must be positive, got {cell} and {window}")
    if phases < 1:
        raise ValueError(f"surface phases must be at least 1, got {phases}")
    lo = xyz[:, :2].min(axis=0)
    zg = np.zeros(len(xyz))
    sg = np.zeros(len(xyz))
    found = 0
    for a in range(phases):
        for b in range(phases):
            surface = _lowest_surface(xyz, lo - cell * np.array([a, b]) / phases, cell, slope, window)
            if surface is not None:
                zg += surface[0]
                sg += surface[1]
                found += 1
    if found == 0:
        return np.zeros(len(xyz), dtype=bool)
    return xyz[:, 2] - zg / found <= threshold + slope_scale * sg / found

"""Direction groups: normals binned on the sphere, in two binnings half a bin apart.

A group is one direction bin of about ``bin_deg`` degrees. The bins are
bands of polar angle, each cut in azimuth so that bins have about equal
area; the first and last bands are caps around the poles, so a horizontal
surface falls in one bin. The second ("turned") binning has its band and
azimuth edges half a bin from the first's: a direction on an edge of one
lies inside a bin of the other (walls along the axes sit exactly on azimuth
edges, and a plane split in two bins could miss "major").
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np


class Directions(NamedTuple):
    """Both binnings of a set of normals, as :func:`bin_normals_both` returns them."""

    bins: np.ndarray    # (n,) int64 bin in the first binning
    bins2: np.ndarray   # (n,) int64 bin in the turned binning
    nbins: int          # bins in the larger of the two


def direction_bins(bin_deg: float, shifted: bool = False) -> tuple[np.ndarray, int]:
    """The table of a binning of the sphere into bins about ``bin_deg`` degrees wide.

    Parameters
    ----------
    bin_deg : float
        Width of a bin (a band of polar angle, and of azimuth on its middle), degrees.
    shifted : bool, optional
        The turned binning: polar caps a full band wide instead of half a band,
        which moves every band edge by half a band.

    Returns
    -------
    table : (bands + 1, 2) float array
        Per band, its first bin and its lower polar edge (radians); the last row
        holds the bin count.
    nbins : int
        Number of bins.

    Examples
    --------
    >>> table, nbins = direction_bins(90.0)
    >>> nbins, table[:, 0].tolist()
    (6, [0.0, 1.0, 5.0, 6.0])
    """
    w = math.radians(bin_deg)
    start = w if shifted else w / 2
    inner = max(1, int(round((math.pi - 2 * start) / w)))
    edges = np.r_[0.0, start + np.arange(inner + 1) * (math.pi - 2 * start) / inner, math.pi]
    per = [1] + [max(1, int(round(2 * math.pi * math.sin(0.5 * (edges[b] + edges[b + 1])) / w)))
                 for b in range(1, len(edges) - 2)] + [1]
    first = np.cumsum([0] + per).astype(np.int64)
    return np.ascontiguousarray(np.c_[first, np.r_[edges[:-1], 0.0][: len(first)]]), int(sum(per))


@nb.njit(cache=True)
def _cos_edges(table):
    # band edges as cosines (descending), so no arccos per point
    bands = table.shape[0] - 1
    cos_edge = np.empty(bands + 1)
    for b in range(bands):
        cos_edge[b] = math.cos(table[b, 1])
    cos_edge[bands] = -2.0
    return cos_edge


@nb.njit(cache=True, inline="always")
def _bin_one(z, az, table, cos_edge, azimuth_offset):
    bands = table.shape[0] - 1
    b = 0
    while b < bands - 1 and z <= cos_edge[b + 1]:
        b += 1
    first = np.int64(table[b, 0])
    per = np.int64(table[b + 1, 0]) - first
    if per == 1:
        return first
    return first + int(az / (2 * math.pi) * per + azimuth_offset) % per


@nb.njit(cache=True, parallel=True)
def _bin_of(normals, table, azimuth_offset, out):
    cos_edge = _cos_edges(table)
    for i in nb.prange(normals.shape[0]):
        az = math.atan2(normals[i, 1], normals[i, 0]) + math.pi
        out[i] = _bin_one(normals[i, 2], az, table, cos_edge, azimuth_offset)


@nb.njit(cache=True, parallel=True)
def _bin_pair(normals, table, table2, out, out2):
    cos_edge = _cos_edges(table)
    cos_edge2 = _cos_edges(table2)
    for i in nb.prange(normals.shape[0]):
        az = math.atan2(normals[i, 1], normals[i, 0]) + math.pi
        out[i] = _bin_one(normals[i, 2], az, table, cos_edge, 0.0)
        out2[i] = _bin_one(normals[i, 2], az, table2, cos_edge2, 0.5)


def bin_normals(normals: np.ndarray, bin_deg: float, turned: bool = False) -> tuple[np.ndarray, int]:
    """Direction bin of each unit normal.

    Parameters
    ----------
    normals : (N, 3) float array
        Unit normals.
    bin_deg : float
        Width of a bin, degrees (see :func:`direction_bins`).
    turned : bool, optional
        Use the second binning, whose band and azimuth edges fall half a bin from the first's.

    Returns
    -------
    bins : (N,) int64 array
        Bin of each normal, 0 for straight up.
    nbins : int
        Number of bins.

    Examples
    --------
    >>> up, side, down = [0, 0, 1.0], [1.0, 0, 0], [0, 0, -1.0]
    >>> bins, nbins = bin_normals(np.array([up, side, down]), 90.0)
    >>> bins.tolist(), nbins
    ([0, 3, 5], 6)
    """
    table, nbins = direction_bins(bin_deg, shifted=turned)
    out = np.empty(len(normals), dtype=np.int64)
    _bin_of(np.ascontiguousarray(normals, dtype=np.float64), table, 0.5 if turned else 0.0, out)
    return out, nbins


def bin_normals_both(normals: np.ndarray, bin_deg: float) -> Directions:
    """Both binnings of :func:`bin_normals` in one pass (the azimuth computed once).

    Parameters
    ----------
    normals : (N, 3) float array
        Unit normals.
    bin_deg : float
        Width of a bin, degrees.

    Returns
    -------
    directions : Directions
        A named tuple ``(bins, bins2, nbins)``: the bins in the first and the turned
        binning, and the larger of their bin counts.

    Examples
    --------
    >>> d = bin_normals_both(np.array([[0, 0, 1.0], [1.0, 0, 0]]), 90.0)
    >>> d.bins.tolist(), d.bins2.tolist(), d.nbins
    ([0, 3], [0, 5], 6)
    """
    table, nbins = direction_bins(bin_deg)
    table2, nbins2 = direction_bins(bin_deg, shifted=True)
    out = np.empty(len(normals), dtype=np.int64)
    out2 = np.empty(len(normals), dtype=np.int64)
    _bin_pair(np.ascontiguousarray(normals, dtype=np.float64), table, table2, out, out2)
    return Directions(out, out2, max(nbins, nbins2))


@nb.njit(cache=True, parallel=True)
def _upward(normals, out):
    """Normals flipped to point up (z >= 0), in one pass (numpy broadcasts the sign row by row, a
    three-element inner loop per point)."""
    for i in nb.prange(normals.shape[0]):
        s = -1.0 if normals[i, 2] < 0 else 1.0
        out[i, 0] = s * normals[i, 0]
        out[i, 1] = s * normals[i, 1]
        out[i, 2] = s * normals[i, 2]
